"""A run's outputs written fast: snapshots refilled from the previous one's bytes, and first
snapshots made from a stored template, hold exactly the bytes of a snapshot built afresh by
HDF5; a template that does not fit is not used; the batched fsync makes every output durable
before the checkpoint or summary that vouches for it."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import warpsph
from warpsph.io import atomic, snapshot, template
from warpsph.io.snapshot import SnapshotWriter, read_snapshot, snapshot_layout, write_snapshot
from warpsph.units import gravitational_units

from conftest import ROOT, SCENES


def particles(n, seed):
    rng = np.random.default_rng(seed)
    return {
        "positions": rng.normal(size=(n, 3)),
        "velocities": rng.normal(size=(n, 3)),
        "masses": np.full(n, 1.0 / n),
        "smoothing_length": rng.uniform(0.1, 0.2, n),
        "internal_energy": rng.uniform(1.0, 2.0, n),
        "density": rng.uniform(0.5, 1.5, n),
        "pressure": rng.uniform(0.5, 1.5, n),
        "particle_id": np.arange(n, dtype=np.int64),
        "body": (np.arange(n) >= n // 2).astype(np.int32),
    }


def test_refilled_snapshots_equal_fresh_ones_byte_for_byte(tmp_path):
    scene = warpsph.load_scene(SCENES / "collision.yaml").data
    units = gravitational_units(7.0e7, 1.7507e27, 6.674e-11)
    writer = SnapshotWriter(templates=None)  # every first snapshot built by HDF5
    # new values (the changed attributes written by HDF5, which shows where their values lie),
    # the same values again, new values (copied into the bytes directly), a value that changes
    # for the first time (HDF5 again), then a new particle count (built afresh)
    diag = lambda kinetic, steps: {"kinetic_energy": kinetic, "steps": steps}  # noqa: E731
    cases = [
        (50, 0, 0.0, diag(1.0, 7)), (50, 1, 0.5, diag(2.0, 7)), (50, 2, 1.0, diag(2.0, 7)),
        (50, 3, 1.25, diag(-3.5, 7)), (50, 4, 1.5, diag(4.0, 9)), (50, 5, 1.75, diag(5.0, 11)), (60, 6, 2.0, diag(3.0, 12)),
    ]
    import h5py

    opened = []
    original_open = h5py.h5f.open
    for k, (n, seed, time, diagnostics) in enumerate(cases):
        state = particles(n, seed)
        refilled, fresh = tmp_path / f"refilled_{k}.hdf5", tmp_path / f"fresh_{k}.hdf5"
        h5py.h5f.open = lambda *a, **kw: opened.append(k) or original_open(*a, **kw)
        try:
            writer.write(refilled, state, time, 3, units, scene, diagnostics)
        finally:
            h5py.h5f.open = original_open
        write_snapshot(fresh, state, time, 3, units, scene, diagnostics)
        assert refilled.read_bytes() == fresh.read_bytes(), k
        back = read_snapshot(refilled)
        assert back["time"] == time and np.array_equal(back["density"], state["density"])
        assert np.allclose(back["positions"], state["positions"], rtol=0, atol=1e-12)
    # HDF5 opened the bytes only where an attribute changed for the first time (snapshot 1: the
    # time and the kinetic energy; 4: the step count) and to find the datasets of a fresh build
    assert set(opened) == {0, 1, 4, 6}, opened


def test_outputs_are_synced_before_the_checkpoint_and_summary(tmp_path, monkeypatch):
    """Every frame, snapshot and index file is fsynced before the next checkpoint is committed
    and before summary.json (the files that vouch for them)."""
    events = []
    real_fsync, real_commit = atomic._fsync, atomic._commit

    def fsync(path):
        events.append(("fsync", str(path)))
        real_fsync(path)

    def commit(tmp, path, durable=True):
        real_commit(tmp, path, durable)
        events.append(("commit", str(path)))

    monkeypatch.setattr(atomic, "_fsync", fsync)
    monkeypatch.setattr(atomic, "_commit", commit)
    out = tmp_path / "run"
    scene = warpsph.load_scene(SCENES / "sod.yaml", {
        "initial.particles": 60, "hydro.smoothing.length": 0.04, "time.t_end": 0.02,
        "time.output_interval": 0.005, "checkpoints.interval": 0.01, "integrator.method": "leapfrog",
    })
    warpsph.run(scene, out_dir=out)
    vouching = [i for i, (kind, path) in enumerate(events) if kind == "commit" and ("checkpoint_" in path or path.endswith("summary.json"))]
    assert len(vouching) >= 2
    for i in vouching:
        outputs_before = {path for kind, path in events[:i] if kind == "commit" and ("frame_" in path or "snapshot_" in path or path.endswith((".pvd", ".csv")))}
        synced_before = {path for kind, path in events[:i] if kind == "fsync"}
        assert outputs_before and outputs_before <= synced_before, events[i]
    # and the index files list every output at the end
    assert (out / "diagnostics.csv").read_text().count("\n") == 1 + len(list((out / "snapshots").glob("*.hdf5")))
    assert (out / "frames.pvd").read_text().count("<DataSet") == len(list((out / "frames").glob("*.vtp")))


# --------------------------------------------------------------------------- templates

UNITS = gravitational_units(7.0e7, 1.7507e27, 6.674e-11)


def collision_scene():
    return warpsph.load_scene(SCENES / "collision.yaml").data


def hdf5_contents(path) -> dict:
    """Everything h5py reads from a file: {object path: (kind, attribute names in order,
    {name: value}, data)}, each value as (dtype, shape, bytes) (a str as itself)."""
    import h5py

    def plain(value):
        if isinstance(value, str):
            return value
        value = np.asarray(value)
        return value.dtype.str, value.shape, value.tobytes()

    out = {}

    def add(name, obj):
        data = plain(obj[...]) if isinstance(obj, h5py.Dataset) else None
        out[name] = (type(obj).__name__, list(obj.attrs), {k: plain(obj.attrs[k]) for k in obj.attrs}, data)

    with h5py.File(path, "r") as f:
        add("/", f)
        f.visititems(add)
    return out


def write_template_run(templates, n=50, seeds=(0, 1, 2)):
    """Three snapshots of one run (new positions, time, kinetic energy and step count each):
    the template is stored once the offsets of the changing values are known."""
    writer = SnapshotWriter(templates=templates)
    for k, seed in enumerate(seeds):
        writer.write(templates.parent / f"run_{seed}.hdf5", particles(n, seed), 0.5 * k, 3, UNITS, collision_scene(),
                     {"kinetic_energy": 1.0 + k, "steps": 7 + k})
    writer.store_template()
    return writer


def test_templated_snapshots_equal_hdf5_builds_and_read_back_alike(tmp_path, monkeypatch):
    templates = tmp_path / "templates"
    write_template_run(templates)
    assert len(list(templates.glob("snapshot-*.tmpl"))) == 1
    # a second run of the same structure (other positions, so another box and shift; another
    # time, energy and step count): neither its first snapshot nor the next goes through HDF5
    def no_hdf5(*args, **kwargs):
        raise AssertionError("HDF5 used")

    for name in ("image", "_write_through_hdf5"):
        monkeypatch.setattr(snapshot.Layout, name, no_hdf5)
    monkeypatch.setattr(snapshot, "data_offsets", no_hdf5)
    writer = SnapshotWriter(templates=templates)
    cases = [(10, 0.75, {"kinetic_energy": -4.25, "steps": 20}), (11, 1.0, {"kinetic_energy": 8.5, "steps": 21})]
    for k, (seed, time, diagnostics) in enumerate(cases):
        writer.write(tmp_path / f"templated_{k}.hdf5", particles(50, seed), time, 3, UNITS, collision_scene(), diagnostics)
    monkeypatch.undo()
    for k, (seed, time, diagnostics) in enumerate(cases):
        fresh = tmp_path / f"fresh_{k}.hdf5"
        write_snapshot(fresh, particles(50, seed), time, 3, UNITS, collision_scene(), diagnostics)
        templated = tmp_path / f"templated_{k}.hdf5"
        assert templated.read_bytes() == fresh.read_bytes(), k
        contents = hdf5_contents(templated)
        assert contents == hdf5_contents(fresh), k
        header = contents["Header"][2]
        assert header["Time"][2] == np.float64(time).tobytes()
        assert contents["Diagnostics"][2]["steps"][2] == np.int64(diagnostics["steps"]).tobytes()
        back = read_snapshot(templated)
        assert np.array_equal(back["density"], particles(50, seed)["density"]) and np.array_equal(back["body"], particles(50, seed)["body"])


@pytest.mark.parametrize("case", ["particle count", "unit factors", "corrupted", "truncated", "other code"])
def test_a_template_that_does_not_fit_is_not_used(tmp_path, monkeypatch, case):
    templates = tmp_path / "templates"
    write_template_run(templates)
    (stored,) = templates.glob("snapshot-*.tmpl")
    n, units = 50, UNITS
    if case == "particle count":  # other shapes: another structure
        n = 60
    elif case == "unit factors":  # the same structure, other values that a template does not patch
        units = gravitational_units(8.0e7, 1.7507e27, 6.674e-11)
    elif case == "corrupted":
        blob = bytearray(stored.read_bytes())
        blob[-40] ^= 0x01  # in the compressed image
        stored.write_bytes(bytes(blob))
    elif case == "truncated":
        stored.write_bytes(stored.read_bytes()[: stored.stat().st_size // 2])
    elif case == "other code":  # another warpsph, numpy, h5py or HDF5
        monkeypatch.setattr(template, "code_key", lambda: "0" * 64)
    state, diagnostics = particles(n, 5), {"kinetic_energy": 3.0, "steps": 9}
    layout = snapshot_layout(state, 0.25, 3, units, collision_scene(), diagnostics)
    structure, _ = template.describe(layout)
    assert (template._file(templates, structure) == stored) == (case in ("unit factors", "corrupted", "truncated"))
    assert template.first_image(templates, layout) is None
    built = []
    real_image = snapshot.Layout.image
    monkeypatch.setattr(snapshot.Layout, "image", lambda self: built.append(1) or real_image(self))
    SnapshotWriter(templates=templates).write(tmp_path / "written.hdf5", state, 0.25, 3, units, collision_scene(), diagnostics)
    assert built == [1]  # built by HDF5
    write_snapshot(tmp_path / "fresh.hdf5", state, 0.25, 3, units, collision_scene(), diagnostics)
    assert (tmp_path / "written.hdf5").read_bytes() == (tmp_path / "fresh.hdf5").read_bytes()


def test_a_template_is_stored_only_where_hdf5_reads_every_point_back(tmp_path):
    writer = write_template_run(tmp_path / "first")
    layout, image, offsets = writer._last
    time = ((("Header", True),), "Time")
    assert time in offsets and any(not isinstance(key[-1], str) for key in offsets)
    folder = tmp_path / "templates"
    for wrong in (0, offsets[time] - 16):  # the superblock; bytes before the value
        assert not template.store(folder, layout, image, {**offsets, time: wrong})
        assert not folder.exists() or not list(folder.iterdir())
    assert template.store(folder, layout, image, offsets)
    assert template.first_image(folder, layout)[0] == image


def test_a_template_folder_that_cannot_be_written_leaves_the_snapshots_as_they_were(tmp_path):
    blocked = tmp_path / "not-a-folder"
    blocked.write_text("a file where the folder would be")
    writer = write_template_run(blocked)
    assert blocked.read_text() == "a file where the folder would be"
    for seed in (0, 1, 2):
        fresh = tmp_path / "fresh.hdf5"
        write_snapshot(fresh, particles(50, seed), 0.5 * seed, 3, UNITS, collision_scene(), {"kinetic_energy": 1.0 + seed, "steps": 7 + seed})
        assert (tmp_path / f"run_{seed}.hdf5").read_bytes() == fresh.read_bytes()
    assert writer._stored is not None  # tried once, not at every sync


def test_templates_are_off_with_the_variable_and_follow_the_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("WARPSPH_TEMPLATE_DIR", "off")
    assert template.template_dir() is None and SnapshotWriter().templates is None
    monkeypatch.delenv("WARPSPH_TEMPLATE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert template.template_dir() == tmp_path / "warpsph" / "snapshot-templates"


def test_a_later_run_writes_its_snapshots_without_importing_h5py(tmp_path, monkeypatch):
    """The first run of a scene stores its template; a later run of it (a new process) writes
    every snapshot without h5py, the same bytes as a run without templates."""
    overrides = {"initial.particles": 60, "hydro.smoothing.length": 0.04, "time.t_end": 0.02, "time.output_interval": 0.005}
    templates = tmp_path / "templates"
    monkeypatch.setenv("WARPSPH_TEMPLATE_DIR", str(templates))
    warpsph.run(warpsph.load_scene(SCENES / "sod.yaml", overrides), out_dir=tmp_path / "first")
    assert len(list(templates.glob("snapshot-*.tmpl"))) == 1
    code = (
        "import json, sys, warpsph; "
        f"warpsph.run(warpsph.load_scene({str(SCENES / 'sod.yaml')!r}, {overrides!r}), out_dir={str(tmp_path / 'later')!r}); "
        "print(json.dumps('h5py' in sys.modules))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) is False
    monkeypatch.setenv("WARPSPH_TEMPLATE_DIR", "off")
    warpsph.run(warpsph.load_scene(SCENES / "sod.yaml", overrides), out_dir=tmp_path / "plain")
    later = sorted((tmp_path / "later" / "snapshots").glob("*.hdf5"))
    assert len(later) == 5
    for path in later:
        assert path.read_bytes() == (tmp_path / "plain" / "snapshots" / path.name).read_bytes(), path.name
