"""HDF5 snapshots written as SWIFT writes them, so that swiftsimio, yt and SWIFT itself read them.

The layout follows SWIFT's single-file snapshots (src/common_io.c, src/single_io.c, src/units.c):

    /Header        BoxSize[3], Time[1], Dimension[1], Redshift[1] = 0, Scale-factor[1] = 1, Shift[3],
                   NumPart_ThisFile / NumPart_Total / NumPart_Total_HighWord / TotalNumberOfParticles /
                   MassTable / Flag_Entropy_ICs / CanHaveTypes [7], NumFilesPerSnapshot[1], ThisFile[1],
                   Code = b"SWIFT" (the format tag readers dispatch on), RunName = b"<scene name>",
                   OutputType = b"FullVolume", SelectOutput = b"Default"
    /Code          Code = b"warpsph", Code Version: the program that wrote the file
    /Units         "Unit length in cgs (U_L)" ... "Unit temperature in cgs (U_T)": the scene's units, [1] each
    /InternalCodeUnits  the same for the units the kernels run in (G = 1 units for planets)
    /Cosmology     "Cosmological run" = [0]; /Policy: hydro, self gravity, ... = [0 or 1]
    /HydroScheme   Adiabatic index, Dimension, Kernel function; /SubgridScheme (empty)
    /Parameters    the resolved scene flattened as SWIFT's parser names parameters, "section:key" (deeper
                   levels joined by ":" too), each value a string; plus InitialConditions:periodic
    /PartType0     Coordinates, Velocities, Masses, SmoothingLengths, InternalEnergies, Densities,
                   Pressures, ParticleIDs [, BodyIDs]; each with SWIFT's unit attributes ("U_M exponent"
                   ... "U_T exponent", "a-scale exponent", "h-scale exponent", the two "Conversion factor
                   to ... CGS" attributes, "Expression for physical CGS units", "Description")
    /Diagnostics   attrs: energies, momenta, ... (warpsph's own; other readers ignore it)

Values are in the scene's units. SWIFT's particles live in the box [0, BoxSize); ours are centred
elsewhere (a tube on [x_lo, x_hi], planets around the origin), so Coordinates are written shifted by
Header/Shift, as SWIFT writes initial conditions it shifted: warpsph position = Coordinates - Shift.
The box: for a periodic tube its period 2 (x_hi - x_lo) starting at x_lo; for a box periodic along
every axis (the 3-D Sod box) that box, its periods starting at box_lo; for a free tube the tube
(widened to hold every particle); for planets a cube centred on the origin, twice as wide as the
farthest particle is from it. SmoothingLengths are warpsph's h (kernel support 2h for the cubic spline).

``read_snapshot`` reads these files and those of warpsph's earlier layout (scalar Header
attributes, no Shift, Parameters named "section.key").
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..config.params import initial_params
from ..errors import SceneError
from .atomic import DeferredSync, atomic_write_bytes, hdf5_image, memory_hdf5, memory_name

# SWIFT's particle types (swift_type_count); ours are all gas, PartType0
PART_TYPES = 7

# dataset -> (particles key, exponents of (U_M, U_L, U_t, U_I, U_T), a-scale exponent, description);
# a-scale exponents as SWIFT's hydro schemes write them (src/hydro/*/hydro_io.h); our runs are not
# cosmological (a = 1), so they change no value
# ("u", "p": internal energy a^(-3 (gamma - 1)) and pressure a^(-3 gamma), resolved per file)
DATASETS = {
    "Coordinates": ("positions", (0, 1, 0, 0, 0), 1.0, "Positions of the particles (warpsph position + Header/Shift)"),
    "Velocities": ("velocities", (0, 1, -1, 0, 0), 0.0, "Velocities of the particles"),
    "Masses": ("masses", (1, 0, 0, 0, 0), 0.0, "Masses of the particles"),
    "SmoothingLengths": (
        "smoothing_length",
        (0, 1, 0, 0, 0),
        1.0,
        "Smoothing lengths h of the particles (kernel support 2h for the cubic spline)",
    ),
    "InternalEnergies": ("internal_energy", (0, 2, -2, 0, 0), "u", "Thermal energies per unit mass of the particles"),
    "Densities": ("density", (1, -3, 0, 0, 0), -3.0, "Densities of the particles"),
    "Pressures": ("pressure", (1, -1, -2, 0, 0), "p", "Pressures of the particles"),
    "ParticleIDs": ("particle_id", (0, 0, 0, 0, 0), 0.0, "Unique IDs of the particles"),
}
BODY_IDS = ("body", (0, 0, 0, 0, 0), 0.0, "Body (planet) each particle started in: 0 or 1")

_BASE = ("U_M", "U_L", "U_t", "U_I", "U_T")
_CGS_SYMBOL = ("g", "cm", "s", "A", "K")
_UNIT_ATTR = {
    "U_M": "Unit mass in cgs (U_M)",
    "U_L": "Unit length in cgs (U_L)",
    "U_t": "Unit time in cgs (U_t)",
    "U_I": "Unit current in cgs (U_I)",
    "U_T": "Unit temperature in cgs (U_T)",
}


def _power(symbol: str, exponent: float) -> str:
    # units_general_cgs_conversion_string: "X ", "X^n " or "X^%7.4f "
    if exponent == 1:
        return f"{symbol} "
    if float(exponent).is_integer():
        return f"{symbol}^{int(exponent)} "
    return f"{symbol}^{exponent:7.4f} "


def cgs_expression(exponents, a_exponent: float) -> str:
    """SWIFT's "Expression for physical CGS units", e.g. "a  U_L  [ cm ]" (src/units.c)."""
    if all(e == 0 for e in exponents):
        return "[ - ] "
    text = " " if a_exponent == 0 else _power("a", a_exponent)
    text += " "  # no h-factors in SWIFT outputs
    text += "".join(_power(s, e) for s, e in zip(_BASE, exponents) if e != 0)
    text += " [ " + "".join(_power(s, e) for s, e in zip(_CGS_SYMBOL, exponents) if e != 0) + "]"
    return text


def _flatten(prefix: str, node, out: dict) -> None:
    if isinstance(node, dict):
        for key, value in node.items():
            _flatten(f"{prefix}:{key}" if prefix else str(key), value, out)
    else:
        out[prefix] = node if isinstance(node, str) else json.dumps(node)


def snapshot_box(scene_data: dict, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """(BoxSize[3], Shift[3], periodic) of a snapshot in scene units; see the module docstring.
    ``scene_data``: the resolved scene (a relaxed-planet cache entry records no initial section)."""
    section = scene_data.get("initial")
    init = initial_params(section) if section is not None else None
    x = np.asarray(positions, dtype=np.float64).reshape(len(positions), -1)
    box_lo, period = init.periodic_box() if init is not None else ((0.0,) * 3, (0.0,) * 3)
    if init is not None and init.dimension == 1:
        lo, hi = (float(v) for v in init.x_range)
        periodic = period[0] > 0.0
        if periodic:
            start, length = lo, 2.0 * (hi - lo)
        else:
            start = min(lo, float(x[:, 0].min())) if len(x) else lo
            length = max(hi, float(x[:, 0].max())) - start if len(x) else hi - lo
        # the unused dimensions get the same length, so the box is never empty in any direction
        return np.full(3, length), np.array([-start, 0.0, 0.0]), periodic
    if all(p > 0.0 for p in period):  # periodic along every axis (the 3-D Sod box): the box itself
        return np.array(period, dtype=np.float64), -np.array(box_lo, dtype=np.float64), True
    reach = float(np.max(np.abs(x))) if len(x) else 1.0
    side = 4.0 * reach if reach > 0 else 1.0
    return np.full(3, side), np.full(3, side / 2.0), False


def _array_attr(group, name, values, dtype) -> None:
    group.attrs.create(name, np.atleast_1d(np.asarray(values, dtype=dtype)))


def _string_attr(group, name, text: str) -> None:
    # fixed-length byte strings, as SWIFT's io_write_attribute_s
    group.attrs.create(name, np.bytes_(text.encode("utf-8")))


def _unit_system(group, cgs: dict) -> None:
    for key in _BASE:
        _array_attr(group, _UNIT_ATTR[key], cgs[key], np.float64)


def _dataset(part, name, data, exponents, a_exponent, description, cgs, cache: dict | None = None) -> None:
    ds = part.create_dataset(name, data=np.asarray(data), track_times=False)
    key = ("dataset attributes", name, exponents, a_exponent, description, tuple(sorted(cgs.items())))
    if cache is not None and key in cache:
        ds.attrs = cache[key]
        return
    if cache is not None:
        cache[key] = ds.attrs
    for symbol, exponent in zip(_BASE, exponents):
        _array_attr(ds, f"{symbol} exponent", exponent, np.float32)
    _array_attr(ds, "h-scale exponent", 0.0, np.float32)
    _array_attr(ds, "a-scale exponent", a_exponent, np.float32)
    _string_attr(ds, "Expression for physical CGS units", cgs_expression(exponents, a_exponent))
    _string_attr(ds, "Lossy compression filter", "None")
    factor = float(np.prod([cgs[s] ** e for s, e in zip(_BASE, exponents)]))
    _array_attr(ds, "Conversion factor to CGS (not including cosmological corrections)", factor, np.float64)
    _array_attr(
        ds, "Conversion factor to physical CGS (including cosmological corrections)", factor, np.float64
    )  # a = 1
    _string_attr(ds, "Description", description)


def _run_groups(
    scene_data: dict, dimension: int, gamma: float, periodic: bool, internal_cgs: dict, scene_cgs: dict
) -> "Layout":
    """The groups that are the same in every snapshot of a run (Code ... Parameters), in order."""
    from ..version import __version__

    f = Layout()
    code = f.create_group("Code")
    _string_attr(code, "Code", "warpsph")
    _string_attr(code, "Code Version", __version__)
    _unit_system(f.create_group("Units"), scene_cgs)
    _unit_system(f.create_group("InternalCodeUnits"), internal_cgs)
    cosmology = f.create_group("Cosmology")
    _array_attr(cosmology, "Cosmological run", 0, np.int32)
    _array_attr(cosmology, "Redshift", 0.0, np.float64)
    _array_attr(cosmology, "Scale-factor", 1.0, np.float64)
    policy = f.create_group("Policy")
    for name, on in (
        ("hydro", True),
        ("self gravity", scene_data.get("gravity") is not None),
        ("external gravity", False),
        ("cosmological integration", False),
    ):
        _array_attr(policy, name, int(on), np.int32)
    hydro = f.create_group("HydroScheme")
    _array_attr(hydro, "Adiabatic index", gamma, np.float32)
    _array_attr(hydro, "Dimension", dimension, np.int32)
    _string_attr(hydro, "Kernel function", str((scene_data.get("hydro") or {}).get("kernel", "cubic_spline")))
    _string_attr(hydro, "Scheme", "warpsph SPH (density-energy, artificial viscosity)")
    f.create_group("SubgridScheme")
    params = f.create_group("Parameters")
    flat: dict = {}
    _flatten("", scene_data, flat)
    flat["InitialConditions:periodic"] = "1" if periodic else "0"
    for key, value in flat.items():
        _string_attr(params, key, value)
    return f


def snapshot_layout(
    particles: dict,
    time: float,
    dimension: int,
    units,
    scene_data: dict,
    diagnostics: dict | None = None,
    cache: dict | None = None,
) -> "Layout":
    """What one snapshot holds (groups, attributes, datasets), before it is written;
    ``particles`` holds host arrays in scene units (keys of DATASETS). ``cache`` (a dict kept
    over a run's snapshots): the parts that do not change are built once and shared."""
    n = len(particles["masses"])
    positions = np.asarray(particles["positions"])
    box, shift, periodic = snapshot_box(scene_data, positions)
    gamma = float((scene_data.get("gas") or {}).get("gamma", 5.0 / 3.0))
    a_exponents = {"u": -3.0 * (gamma - 1.0), "p": -3.0 * gamma}
    scene_cgs, internal_cgs = units.cgs_factors(), units.internal_cgs_factors()
    counts = np.zeros(PART_TYPES, dtype=np.int64)
    counts[0] = n
    f = Layout(track_order=True)
    header = f.create_group("Header")
    _array_attr(header, "BoxSize", box, np.float64)
    _array_attr(header, "Time", time, np.float64)
    _array_attr(header, "Dimension", dimension, np.int32)
    _array_attr(header, "Redshift", 0.0, np.float64)
    _array_attr(header, "Scale-factor", 1.0, np.float64)
    _string_attr(header, "Code", "SWIFT")
    _string_attr(header, "RunName", str(scene_data["scene"]["name"]))
    _array_attr(header, "Shift", shift, np.float64)
    _array_attr(header, "NumPartTypes", PART_TYPES, np.int32)
    _array_attr(header, "NumPart_ThisFile", counts, np.int64)
    _array_attr(header, "NumPart_Total", counts & 0xFFFFFFFF, np.uint32)
    _array_attr(header, "NumPart_Total_HighWord", counts >> 32, np.uint32)
    _array_attr(header, "TotalNumberOfParticles", counts, np.int64)
    _array_attr(header, "MassTable", np.zeros(PART_TYPES), np.float64)
    _array_attr(header, "Flag_Entropy_ICs", np.zeros(PART_TYPES), np.uint32)
    _array_attr(header, "NumFilesPerSnapshot", 1, np.int32)
    _array_attr(header, "ThisFile", 0, np.int32)
    _array_attr(header, "CanHaveTypes", counts > 0, np.int32)
    _string_attr(header, "OutputType", "FullVolume")
    _string_attr(header, "SelectOutput", "Default")
    # keyed on the objects themselves, which the entry keeps alive (so their ids stay theirs)
    key = ("run groups", id(scene_data), id(units), dimension, periodic)
    entry = None if cache is None else cache.get(key)
    if entry is None:
        entry = (scene_data, units, _run_groups(scene_data, dimension, gamma, periodic, internal_cgs, scene_cgs))
        if cache is not None:
            cache[key] = entry
    f.members.update(entry[2].members)
    part = f.create_group("PartType0")
    _array_attr(part, "NumberOfParticles", n, np.int64)
    _array_attr(part, "TotalNumberOfParticles", n, np.int64)
    for name, (key, exponents, a_exp, description) in DATASETS.items():
        data = positions + shift[: positions.shape[1]] if name == "Coordinates" else particles[key]
        a_exp = a_exponents.get(a_exp, a_exp)
        _dataset(part, name, data, exponents, a_exp, description, scene_cgs, cache)
    if particles.get("body") is not None:
        key, exponents, a_exp, description = BODY_IDS
        _dataset(
            part,
            "BodyIDs",
            np.asarray(particles["body"], dtype=np.int32),
            exponents,
            a_exp,
            description,
            scene_cgs,
            cache,
        )
    if diagnostics:
        diag = f.create_group("Diagnostics")
        for key, value in diagnostics.items():
            diag.attrs[key] = value
    return f


def write_snapshot(
    path, particles: dict, time: float, dimension: int, units, scene_data: dict, diagnostics: dict | None = None
) -> None:
    """Write one snapshot; ``particles`` holds host arrays in scene units (keys of DATASETS)."""
    atomic_write_bytes(path, snapshot_layout(particles, time, dimension, units, scene_data, diagnostics).image())


class SnapshotWriter:
    """A run's snapshots, written fast: the first is built from its layout; each later one
    starts from the previous file's bytes and overwrites in place only the attributes and
    datasets whose values changed (same type and shape; anything else is built afresh).
    HDF5 takes 0.1-0.3 ms to create an attribute and a snapshot has about 250 (most of them
    the scene's parameters and units, the same in every snapshot). A dataset's values are
    copied straight into the bytes at its data's offset in the file (contiguous, as h5py
    stores them); the changed attributes go through HDF5. An overwritten file holds the same
    bytes as one built afresh (tests/test_snapshot_writer.py)."""

    def __init__(self, defer: DeferredSync | None = None):
        self.defer = defer
        self._last: tuple[Layout, bytes, dict] | None = None
        self._cache: dict = {}  # snapshot_layout's unchanging parts

    def write(
        self,
        path,
        particles: dict,
        time: float,
        dimension: int,
        units,
        scene_data: dict,
        diagnostics: dict | None = None,
    ) -> None:
        layout = snapshot_layout(particles, time, dimension, units, scene_data, diagnostics, self._cache)
        image = None
        if self._last is not None:
            before, before_image, offsets = self._last
            image = layout.refill(before, before_image, offsets)
        if image is None:
            image = layout.image()
            offsets = data_offsets(image, layout)
        atomic_write_bytes(path, image, self.defer)
        self._last = (layout, image, offsets)


def data_offsets(image: bytes, layout: "Layout") -> dict:
    """{member path: byte offset} of every dataset of ``layout`` whose data lie contiguous in
    ``image`` exactly as the array's bytes (same dtype, little-endian); the others are left
    out (their values are written through HDF5)."""
    import h5py

    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_fapl_core(backing_store=False)
    fapl.set_file_image(image)
    fid = h5py.h5f.open(memory_name().encode(), h5py.h5f.ACC_RDONLY, fapl=fapl)
    offsets = {}

    def visit(gid, group, path):
        for name, member in group.members.items():
            here = path + ((name, isinstance(member, Layout)),)
            if isinstance(member, Layout):
                visit(h5py.h5g.open(gid, name.encode()), member, here)
                continue
            dataset = h5py.h5d.open(gid, name.encode())
            offset, data = dataset.get_offset(), member.data
            if (
                offset is not None
                and dataset.dtype == data.dtype
                and data.dtype.byteorder in "<=|"
                and dataset.get_storage_size() == data.nbytes
            ):
                offsets[here] = offset

    try:
        visit(h5py.h5g.open(fid, b"/"), layout, ())
    finally:
        fid.close()
    return offsets


class Attributes(dict):
    """An object's attributes to be, in creation order, set as in h5py (``attrs[name] = value``
    or ``attrs.create(name, value)``)."""

    def create(self, name: str, data) -> None:
        self[name] = data


class DatasetLayout:
    """A dataset to be: its data, h5py's create_dataset options, its attributes."""

    def __init__(self, data, options: dict):
        self.data = np.array(data)  # a copy: the next snapshot is compared with it
        self.options = options
        self.attrs = Attributes()


class Layout:
    """A group of an HDF5 file to be: attributes, subgroups and datasets in creation order
    (``create_group``, ``attrs``, ``create_dataset`` as in h5py). The root's ``options`` go to
    h5py.File (e.g. track_order=True)."""

    def __init__(self, **options):
        self.options = options
        self.attrs = Attributes()
        self.members: dict[str, Layout | DatasetLayout] = {}

    def create_group(self, name: str) -> "Layout":
        self.members[name] = group = Layout()
        return group

    def create_dataset(self, name: str, data, **options) -> DatasetLayout:
        self.members[name] = dataset = DatasetLayout(data, options)
        return dataset

    def image(self) -> bytes:
        """The bytes of an HDF5 file holding this layout, built in memory."""
        f = memory_hdf5(**self.options)
        try:
            self._write(f)
        except BaseException:
            f.close()
            raise
        return hdf5_image(f)

    def _write(self, group) -> None:
        for name, value in self.attrs.items():
            group.attrs.create(name, value)
        for name, member in self.members.items():
            if isinstance(member, Layout):
                member._write(group.create_group(name))
            else:
                dataset = group.create_dataset(name, data=member.data, **member.options)
                for key, value in member.attrs.items():
                    dataset.attrs.create(key, value)

    def refill(self, before: "Layout", image: bytes, offsets: dict | None = None) -> bytes | None:
        """The bytes of this layout made from ``image`` (the bytes of layout ``before``) by
        overwriting what changed; None where anything differs in more than its values.
        ``offsets``: byte offsets of values in ``image`` that are copied into the bytes directly,
        keyed by member path (a dataset's data, see :func:`data_offsets`) or by (member path,
        attribute name) (a numeric attribute's value; learned here, see
        :func:`_learn_attribute_offsets`, and added to ``offsets``). Everything else changed
        goes through HDF5."""
        changes: list = []
        if self.options != before.options or not _changes(self, before, (), changes):
            return None
        offsets = {} if offsets is None else offsets
        patched = bytearray(image)
        through_hdf5 = []
        for path, attribute, value in changes:
            key = path if attribute is None else (path, attribute)
            if key in offsets:
                data = value.tobytes() if attribute is None else _attribute_bytes(value)
                patched[offsets[key] : offsets[key] + len(data)] = data
            else:
                through_hdf5.append((path, attribute, value))
        if not through_hdf5:
            return bytes(patched)
        result = self._write_through_hdf5(bytes(patched), through_hdf5)
        _learn_attribute_offsets(patched, result, before, through_hdf5, offsets)
        return result

    def _write_through_hdf5(self, image: bytes, changes: list) -> bytes:
        """``image`` with ``changes`` (member path, attribute or None, value) written by HDF5."""
        import h5py

        fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
        fapl.set_fapl_core(backing_store=False)
        fapl.set_file_image(image)
        fid = h5py.h5f.open(memory_name().encode(), h5py.h5f.ACC_RDWR, fapl=fapl)
        try:  # h5py's low-level calls: its File and Group objects cost ~0.1 ms per access
            root = h5py.h5g.open(fid, b"/")
            for path, attribute, value in changes:
                target = root
                for name, is_group in path:
                    target = (h5py.h5g.open if is_group else h5py.h5d.open)(target, name.encode())
                if attribute is None:
                    target.write(h5py.h5s.ALL, h5py.h5s.ALL, np.ascontiguousarray(value))
                else:
                    attr = h5py.h5a.open(target, attribute.encode())
                    attr.write(np.ascontiguousarray(value, dtype=attr.dtype))
            h5py.h5f.flush(fid)
            return fid.get_file_image()
        finally:
            fid.close()


def _changes(new, old, path: tuple, out: list) -> bool:
    """Append to ``out`` the (member path, attribute name or None for a dataset's data, value)
    in which layout (or dataset) ``new`` differs from ``old``; False where one differs in more
    than values (members, order, shapes, types), so that overwriting cannot make it."""
    if new is old:  # a part shared by the two (snapshot_layout's cache)
        return True
    if type(new) is not type(old) or new.attrs.keys() != old.attrs.keys():
        return False
    for name, value in () if new.attrs is old.attrs else new.attrs.items():
        before = old.attrs[name]
        if not _same_value(value, before):
            if not _overwritable(value, before):
                return False
            out.append((path, name, value))
    if isinstance(new, DatasetLayout):
        data, before = new.data, old.data
        if data.shape != before.shape or data.dtype != before.dtype or new.options != old.options:
            return False
        if data.tobytes() != before.tobytes():
            out.append((path, None, data))
        return True
    if list(new.members) != list(old.members):
        return False
    return all(
        _changes(member, old.members[name], path + ((name, isinstance(member, Layout)),), out)
        for name, member in new.members.items()
    )


def _attribute_bytes(value) -> bytes:
    """A numeric attribute's value as HDF5 stores it (h5py: a Python float as float64, an int as
    int64, an array in its own dtype; little-endian here)."""
    return np.ascontiguousarray(value).tobytes()


def _attribute_value(layout: "Layout", path: tuple, attribute: str):
    for name, _ in path:
        layout = layout.members[name]
    return layout.attrs[attribute]


def _learn_attribute_offsets(image: bytes, result: bytes, before: "Layout", changes: list, offsets: dict) -> None:
    """Add to ``offsets`` where HDF5 keeps the values of the attributes it just overwrote
    (``changes``), found by comparing the bytes before (``image``) and after (``result``): the
    one place where the old value's bytes became the new value's. Only if those places account
    for every byte that changed (HDF5 stores a fixed-size attribute's value in place in the
    object header; a header with a checksum, or a value moved elsewhere, changes other bytes too
    and nothing is learned). The values are then copied into the next snapshots' bytes like the
    datasets', and HDF5 is not opened at all once every changing value has its offset."""
    if len(image) != len(result):
        return
    old_bytes, new_bytes = np.frombuffer(image, np.uint8), np.frombuffer(result, np.uint8)
    changed = old_bytes != new_bytes
    covered = np.zeros(len(result), dtype=bool)
    found = {}
    for path, attribute, value in changes:
        if attribute is None:
            return  # a dataset written by HDF5: its bytes changed too (data_offsets did not find it)
        new, old = _attribute_bytes(value), _attribute_bytes(_attribute_value(before, path, attribute))
        places = []
        start = result.find(new)
        while start >= 0 and len(places) < 2:
            if image[start : start + len(old)] == old:
                places.append(start)
            start = result.find(new, start + 1)
        if len(places) != 1:
            return
        found[(path, attribute)] = places[0]
        covered[places[0] : places[0] + len(new)] = True
    if not np.any(changed & ~covered):
        offsets.update(found)


def _same_value(a, b) -> bool:
    """The same attribute value, bit for bit (a NaN equals itself)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return a == b or (a != a and b != b)
    return a == b


def _overwritable(a, b) -> bool:
    """A changed attribute value that can be written over the old one: a number of the same
    Python type or a numeric array of the same dtype and shape (strings change their storage)."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.dtype.kind in "biuf"
    return type(a) is type(b) and isinstance(a, (int, float, np.integer, np.floating)) and not isinstance(a, bool)


def _first(value):
    """A SWIFT 1-element array attribute (or an earlier scalar one) as a Python value."""
    arr = np.asarray(value)
    item = arr.reshape(-1)[0] if arr.size else None
    if isinstance(item, bytes):
        return item.decode("utf-8")
    return item.item() if isinstance(item, np.generic) else item


#: Value rules of the /PartType0 datasets read (hdf5_checks.check_values) and what they mean.
_RULES = {
    "Masses": ("positive", "masses must be positive"),
    "SmoothingLengths": ("positive", "smoothing lengths must be positive"),
    "InternalEnergies": ("nonnegative", "internal energies must be >= 0"),
    "ParticleIDs": ("nonnegative", "particle IDs are >= 0"),
}
_VECTOR_SHAPES = ((None,), (None, 1), (None, 2), (None, 3))


def read_snapshot(path) -> dict:
    """Read a warpsph (or SWIFT-layout) snapshot, checking every attribute and dataset it uses
    (io/hdf5_checks.py: no links out of the file, dtypes, shapes against the particle count,
    sizes before reading, finite values, masses and h > 0, energies >= 0); a bad file raises
    SceneError naming the file and the dataset.

    Positions come back in warpsph's frame (Coordinates - Header/Shift); ``units`` holds the /Units
    cgs factors by attribute name; ``layout`` is "swift" or "warpsph-0" (files of the earlier layout)."""
    from .hdf5_checks import CheckedFile, check_number, check_values

    path = Path(path)
    with CheckedFile(path, what="snapshot file") as checked:
        if checked.group("/PartType0", required=False) is None or checked.group("/Header", required=False) is None:
            raise SceneError(f"{path}: not a snapshot (expected groups /Header and /PartType0)")
        time = checked.attribute("/Header", "Time", "fiu", required=False)
        time = 0.0 if time is None else float(time)
        check_number(checked, "/Header/@Time", time)
        dimension = checked.attribute("/Header", "Dimension", "iu", required=False)
        dimension = 3 if dimension is None else int(dimension)
        if dimension not in (1, 2, 3):
            raise checked.fail("/Header/@Dimension", f"{dimension}; expected 1, 2 or 3")
        out = {"time": time, "dimension": dimension}
        shift = checked.attribute("/Header", "Shift", "f", max_values=3, required=False)
        out["layout"] = "swift" if shift is not None else "warpsph-0"
        if shift is not None:
            check_values(checked, "/Header/@Shift", shift)
        units = {}
        if checked.group("/Units", required=False) is not None:
            names = list(checked.group("/Units").attrs.keys())
            if len(names) > 64:
                raise checked.fail("/Units", f"{len(names)} attributes; a unit system has 5")
            units = {k: checked.attribute("/Units", k, "fius", max_bytes=256) for k in names}
        out["units"] = units
        coords = checked.dataset("/PartType0/Coordinates", "f", _VECTOR_SHAPES)
        n = coords.shape[0]
        if shift is not None and len(coords.shape) == 2 and len(shift) < coords.shape[1]:
            raise checked.fail("/Header/@Shift", f"{len(shift)} values for {coords.shape[1]}-column Coordinates")
        planned = {"Coordinates": coords}
        for name in DATASETS:
            if name != "Coordinates":
                shape = coords.shape if name == "Velocities" else (n,)
                planned[name] = checked.dataset(f"/PartType0/{name}", "iu" if name == "ParticleIDs" else "f", shape)
        body = checked.dataset("/PartType0/BodyIDs", "iu", (n,), required=False)
        for name, (key, *_rest) in DATASETS.items():
            data = checked.read(planned[name])
            rule, what = _RULES.get(name, (None, ""))
            check_values(checked, f"/PartType0/{name}", data, rule, what)
            if name == "Coordinates" and shift is not None:
                data = (
                    (data - shift[: data.shape[1]].astype(data.dtype))
                    if data.ndim == 2
                    else data - data.dtype.type(shift[0])
                )
            out[key] = data
        out["body"] = None
        if body is not None:
            out["body"] = checked.read(body)
            check_values(checked, "/PartType0/BodyIDs", out["body"], "nonnegative", "body numbers are >= 0")
    if n == 0:
        raise SceneError(f"{path}: the snapshot holds no particles")
    return out
