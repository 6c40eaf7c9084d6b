"""Fuzz of the files warpsph reads back: random mutations of a real checkpoint (resumed through
the command line's main) and of a real relaxed-planet cache entry (read by planets_setup).

Every mutation must end in exit 0, 2, 3 or 4 with one stderr line and no traceback; a mutation
that breaks a stated rule (docs/robustness.md, "What is validated on read": types, shapes,
finite values, ranges, links, declared sizes) must never end in exit 0 for a checkpoint, and for
a cache entry must give exactly one notice naming the file and a fresh relaxation.
Derandomized and bounded: the same examples on every run, well under a minute."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest
from conftest import SCENES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_read_validation import folder_state, one_line, planet_scene

import warpsph
from warpsph.cli import main as warpsph_main

FUZZ = settings(
    derandomize=True,
    deadline=None,
    database=None,
    max_examples=60,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
HUGE = 2**40
VALUES = [np.nan, np.inf, -np.inf, -1.0, 0.0, 1e300, -1e300, 0.5]
DTYPES = ["f4", "i8", "S8", "compound", "vlen-str"]


def _dtype(name):
    return (
        np.dtype([("a", "f8"), ("b", "i4")])
        if name == "compound"
        else h5py.string_dtype()
        if name == "vlen-str"
        else np.dtype(name)
    )


def _recast(data: np.ndarray, name: str) -> np.ndarray:
    dtype = _dtype(name)
    if dtype.kind == "V":
        return np.zeros(data.shape, dtype=dtype)
    if dtype.kind in "SO":
        return np.full(data.shape, "1.0", dtype=object if dtype.kind == "O" else "S8")
    with np.errstate(all="ignore"):
        return np.nan_to_num(data).astype(dtype)


def dataset_mutation(datasets, int_datasets):
    """(dataset, operation, argument) for one dataset of a group."""
    name = st.sampled_from(datasets)
    return st.one_of(
        st.tuples(name, st.just("value"), st.tuples(st.sampled_from(VALUES), st.integers(0, 10**6), st.integers(0, 6))),
        st.tuples(name, st.just("dtype"), st.sampled_from(DTYPES)),
        st.tuples(name, st.just("rows"), st.sampled_from([-1, 1, -(10**6)])),
        st.tuples(name, st.just("columns"), st.sampled_from([-1, 1])),
        st.tuples(
            name, st.sampled_from(["delete", "huge", "external", "virtual", "soft", "unknown sibling"]), st.none()
        ),
    )


def apply_dataset(f, group: str, name: str, op: str, arg, tmp) -> bool:
    """Apply one mutation to dataset ``name`` of ``group``; True if it breaks a stated rule
    (KINDS, :func:`breaks_value`, shapes, links, declared size), False if not, None for a
    value written over an equal one (nothing changed)."""
    g = f[group]
    data = g[name][...]
    n = data.shape[0]
    if op == "value":
        value, row, column = arg
        row %= n
        index = (row,) if data.ndim == 1 else (row, column % data.shape[1])
        if data.dtype.kind in "iu":
            value = -1 if value < 0 else 2**62 if value > 1 else 0
        old = data[index].copy()
        data[index] = value
        g[name][...] = data
        new = data[index]
        if old == new or (data.dtype.kind == "f" and np.isnan(old) and np.isnan(new)):
            return None  # unchanged
        return breaks_value(group, name, index, new)
    del g[name]
    if op == "dtype":
        g.create_dataset(name, data=_recast(data, arg), dtype=h5py.string_dtype() if arg == "vlen-str" else None)
        return _dtype(arg).kind not in KINDS[name]
    if op == "rows":
        rows = max(0, n + arg)
        g.create_dataset(name, data=np.resize(data, (rows, *data.shape[1:])))
        return True
    if op == "columns":
        shape = (n, max(1, data.shape[1] + arg)) if data.ndim == 2 else (n, 2)
        g.create_dataset(name, data=np.zeros(shape, dtype=data.dtype))
        return True
    if op == "delete":
        return True
    if op == "huge":
        g.create_dataset(
            name, shape=(HUGE, *data.shape[1:]), chunks=(1024, *data.shape[1:]), dtype=data.dtype, compression="gzip"
        )
        return True
    other = tmp / "elsewhere.hdf5"
    with h5py.File(other, "w") as e:
        e.create_dataset("data", data=data)
    if op == "external":
        g[name] = h5py.ExternalLink(str(other), "/data")
        return True
    if op == "virtual":
        layout = h5py.VirtualLayout(shape=data.shape, dtype=data.dtype)
        layout[...] = h5py.VirtualSource(str(other), "data", shape=data.shape)
        g.create_virtual_dataset(name, layout)
        return True
    if op == "soft":  # the same values, elsewhere in the same file: allowed
        f.create_dataset(f"/Moved_{name}", data=data)
        g[name] = h5py.SoftLink(f"/Moved_{name}")
        return False
    g.create_dataset(name, data=data)  # "unknown sibling": an extra dataset next to it, ignored
    g.create_dataset(f"{name}_extra", data=np.full(3, np.nan))
    return False


#: dtype kinds each dataset may have
KINDS = {
    "Y": "f",
    "F": "f",
    "SmoothingLengths": "f",
    "Masses": "f",
    "ParticleIDs": "iu",
    "Coordinates": "f",
    "Velocities": "f",
    "InternalEnergies": "f",
    "Densities": "f",
    "Pressures": "f",
}


def breaks_value(group, name, index, value) -> bool:
    """Whether a value at ``index`` of a dataset breaks its rule (non-finite anywhere; masses and
    h > 0, IDs and energies >= 0; a 1-D checkpoint's unused columns 0)."""
    if isinstance(value, float | np.floating) and not np.isfinite(value):
        return True
    if name in ("Masses", "SmoothingLengths"):
        return not value > 0
    if name in ("ParticleIDs", "InternalEnergies"):
        return value < 0
    if name in ("Y", "F") and index[1] in (1, 2, 4, 5):
        return value != 0  # the sod run is 1-D
    if name == "Y" and index[1] == 6:
        return value < 0
    return False


# --------------------------------------------------------------------------- checkpoints

#: /Run attribute -> (kind, low, low allowed?) of its rule
RUN_ATTRIBUTES = {
    "time": ("f", 0.0, True),
    "dt_next": ("f", 0.0, False),
    "grid_cell": ("f", 0.0, False),
    "elapsed_stepping_s": ("f", 0.0, True),
    "step": ("i", 0, True),
    "next_output": ("i", 0, True),
    "output_index": ("i", 1, True),
    "evaluations": ("i", 0, True),
    "rejected_steps": ("i", 0, True),
}
ATTRIBUTE_VALUES = [np.nan, np.inf, -1.0, 0.0, 1e300, -1, 0, 2**40, "5"]


def attribute_mutation():
    return st.one_of(
        st.tuples(st.sampled_from(sorted(RUN_ATTRIBUTES)), st.just("set"), st.sampled_from(ATTRIBUTE_VALUES)),
        st.tuples(
            st.sampled_from(["grid_dims"]),
            st.just("set"),
            st.sampled_from([[0, 1, 1], [2**30, 2**30, 1], [77.0, 1.0, 1.0], [77, 1], "77", [-1, 1, 1]]),
        ),
        st.tuples(
            st.sampled_from(["records"]),
            st.just("set"),
            st.sampled_from(
                ["[" * 20000, "{}", "[]", "not json", '[{"time": "a"}, {}]', "[1, 2]", '[{"t": Infinity}, {"t": 0}]']
            ),
        ),
        st.tuples(
            st.sampled_from(sorted(RUN_ATTRIBUTES) + ["grid_dims", "records", "integrator", "scene", "format"]),
            st.just("delete"),
            st.none(),
        ),
        st.tuples(st.just("unknown"), st.just("add"), st.none()),
    )


def apply_attribute(f, name, op, value) -> bool:
    attrs = f["Run"].attrs
    if op == "add":
        attrs["comment"] = "an attribute warpsph does not know"
        return False
    if op == "delete":
        del attrs[name]
        return True
    attrs[name] = np.asarray(value) if isinstance(value, list) else value
    if name in ("grid_dims", "records"):
        return True  # every value offered breaks the rule
    kind, low, closed = RUN_ATTRIBUTES[name]
    if isinstance(value, str) or (kind == "f") != isinstance(value, float):
        return True
    if isinstance(value, float) and not np.isfinite(value):
        return True
    return value < low or (value == low and not closed)


@pytest.fixture(scope="module")
def sod_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fuzz_sod") / "run"
    scene = warpsph.load_scene(
        SCENES / "sod.yaml", {"time.t_end": 0.02, "time.output_interval": 0.01, "checkpoints.interval": 0.01}
    )
    warpsph.run(scene, out_dir=out)
    return out


def check_outcome(code: int, stderr: str, refuse: bool, what: str) -> None:
    assert code in (0, 2, 3, 4), (what, code, stderr)
    assert "Traceback" not in stderr, (what, stderr)
    if code != 0:
        one_line(stderr)
    if refuse:
        assert code == 2, (what, "a file that breaks a rule was not refused", code, stderr)


@FUZZ
@given(
    mutation=st.one_of(
        dataset_mutation(["Y", "F", "SmoothingLengths", "Masses", "ParticleIDs"], ["ParticleIDs"]).map(
            lambda m: ("dataset", m)
        ),
        attribute_mutation().map(lambda m: ("attribute", m)),
    )
)
def test_mutated_checkpoints_resume_or_are_refused(mutation, sod_run, tmp_path, capsys):
    out = tmp_path / "run"
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(sod_run, out)
    ckpt = sorted((out / "checkpoints").glob("checkpoint_*.hdf5"))[-1]
    kind, args = mutation
    with h5py.File(ckpt, "r+") as f:
        refuse = bool(apply_dataset(f, "State", *args, tmp_path) if kind == "dataset" else apply_attribute(f, *args))
    before = folder_state(out)
    capsys.readouterr()
    code = warpsph_main(["--resume", str(out), "--quiet", "--set", "time.t_end=0.03"])
    check_outcome(code, capsys.readouterr().err, refuse, mutation)
    if code == 2:
        assert folder_state(out) == before, mutation  # a refused resume changes nothing


# --------------------------------------------------------------------------- cache entries


@pytest.fixture(scope="module")
def cached_planet(tmp_path_factory):
    """A relaxed 60-particle planet in its cache: (scene, entry path, the entry's bytes)."""
    from warpsph.initial.planets import planets_setup

    folder = tmp_path_factory.mktemp("fuzz_cache")
    scene = warpsph.load_scene(
        planet_scene(
            folder,
            {"particles": 60, "mass": 6e24, "radius": 6.4e6},
            {"dynamical_times": 0.2, "max_dynamical_times": 0.2},
        )
    )
    planets_setup(scene)
    entry = next((folder / "cache").glob("planet-*.hdf5"))
    return scene, entry, entry.read_bytes()


def cache_mutation():
    particle = dataset_mutation(
        ["Coordinates", "Velocities", "Masses", "SmoothingLengths", "InternalEnergies", "ParticleIDs"], ["ParticleIDs"]
    )
    return st.one_of(
        particle.map(lambda m: ("dataset", m)),
        st.tuples(
            st.sampled_from([("RelaxedPlanet", "key"), ("RelaxedPlanet", "sha256"), ("Header", "Shift")]),
            st.sampled_from(["delete", "garble"]),
        ).map(lambda m: ("stamp", m)),
        st.tuples(
            st.sampled_from([("Header", "Time"), ("Header", "Dimension"), ("Units", "Unit length in cgs (U_L)")]),
            st.sampled_from([np.nan, 7, -1.0, "x"]),
        ).map(lambda m: ("header", m)),
    )


def _signature(group, name):
    """(dtype, shape, bytes) of an ordinary dataset of ``group``; None for anything else."""
    link = group.get(name, getlink=True)
    if not isinstance(link, h5py.HardLink) or group[name].is_virtual or group[name].external:
        return None
    ds = group[name]
    return (ds.dtype.str, ds.shape, ds[...].tobytes()) if ds.size < 10**6 else None


def apply_cache(f, kind, args, tmp) -> bool | None:
    """Apply one mutation; True: the entry must be ignored, None: either outcome is allowed."""
    if kind == "dataset":
        name, op, arg = args
        before = _signature(f["PartType0"], name)
        apply_dataset(f, "PartType0", name, op, arg, tmp)
        if op in ("soft", "unknown sibling") or _signature(f["PartType0"], name) == before:
            return None  # the same values (linked inside the file), or an extra dataset: either outcome
        return True  # any change of type, shape, values or storage alters the checksum or is refused
    if kind == "stamp":
        (group, name), op = args
        if op == "delete":
            del f[group].attrs[name]
        else:
            value = f[group].attrs[name]
            f[group].attrs[name] = value[::-1] if isinstance(value, str) else np.asarray(value) + 1.0
        return True
    (group, name), value = args
    f[group].attrs[name] = value if isinstance(value, str) else np.array([value])
    # the cache is SI whatever /Units says; read_snapshot checks Time (finite) and Dimension
    if name == "Time":
        return isinstance(value, str) or not np.isfinite(value) or None
    return None if group == "Units" else value not in (1, 2, 3)


@FUZZ
@given(mutation=cache_mutation())
def test_mutated_cache_entries_are_used_or_ignored_with_one_notice(
    mutation, cached_planet, tmp_path, monkeypatch, capsys
):
    from warpsph.initial import relax
    from warpsph.initial.planets import planets_setup

    scene, entry, pristine = cached_planet
    entry.write_bytes(pristine)
    with h5py.File(entry, "r+") as f:
        must_ignore = apply_cache(f, *mutation, tmp_path)
    calls = []
    real = relax.relax_body
    monkeypatch.setattr(relax, "relax_body", lambda *a, **k: calls.append(1) or real(*a, **k))
    capsys.readouterr()
    planets_setup(scene)  # never raises for a bad cache entry
    notices = [line for line in capsys.readouterr().err.splitlines() if "ignoring the cached planet" in line]
    assert len(notices) <= 1 and len(calls) == len(notices), (mutation, notices, calls)
    if must_ignore:
        assert len(notices) == 1 and str(entry) in notices[0], (mutation, notices)
    if must_ignore is False:
        assert not notices, (mutation, notices)
    monkeypatch.undo()
