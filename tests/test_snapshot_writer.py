"""A run's outputs written fast: snapshots refilled from the previous one's bytes hold exactly
the bytes of a snapshot built afresh by HDF5; the batched fsync makes every output durable
before the checkpoint or summary that vouches for it."""

import numpy as np
from conftest import SCENES

import warpsph
from warpsph.config.units import gravitational_units
from warpsph.io import atomic
from warpsph.io.snapshot import SnapshotWriter, read_snapshot, write_snapshot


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
    writer = SnapshotWriter()
    # new values (the changed attributes written by HDF5, which shows where their values lie),
    # the same values again, new values (copied into the bytes directly), a value that changes
    # for the first time (HDF5 again), then a new particle count (built afresh)
    diag = lambda kinetic, steps: {"kinetic_energy": kinetic, "steps": steps}  # noqa: E731
    cases = [
        (50, 0, 0.0, diag(1.0, 7)),
        (50, 1, 0.5, diag(2.0, 7)),
        (50, 2, 1.0, diag(2.0, 7)),
        (50, 3, 1.25, diag(-3.5, 7)),
        (50, 4, 1.5, diag(4.0, 9)),
        (50, 5, 1.75, diag(5.0, 11)),
        (60, 6, 2.0, diag(3.0, 12)),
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
    scene = warpsph.load_scene(
        SCENES / "sod.yaml",
        {
            "initial.particles": 60,
            "hydro.smoothing.length": 0.04,
            "time.t_end": 0.02,
            "time.output_interval": 0.005,
            "checkpoints.interval": 0.01,
            "integrator.method": "leapfrog",
        },
    )
    warpsph.run(scene, out_dir=out)
    vouching = [
        i
        for i, (kind, path) in enumerate(events)
        if kind == "commit" and ("checkpoint_" in path or path.endswith("summary.json"))
    ]
    assert len(vouching) >= 2
    for i in vouching:
        outputs_before = {
            path
            for kind, path in events[:i]
            if kind == "commit" and ("frame_" in path or "snapshot_" in path or path.endswith((".pvd", ".csv")))
        }
        synced_before = {path for kind, path in events[:i] if kind == "fsync"}
        assert outputs_before and outputs_before <= synced_before, events[i]
    # and the index files list every output at the end
    assert (out / "diagnostics.csv").read_text().count("\n") == 1 + len(list((out / "snapshots").glob("*.hdf5")))
    assert (out / "frames.pvd").read_text().count("<DataSet") == len(list((out / "frames").glob("*.vtp")))


def test_a_box_periodic_along_every_axis_is_the_snapshots_box(tmp_path):
    """The 3-D Sod box (periodic in x, y and z) writes its own box: BoxSize = the periods,
    Shift = -box_lo, periodic, so that every Coordinate lies in [0, BoxSize) as SWIFT's do; the
    positions read back are warpsph's."""
    import h5py

    from warpsph.config.params import Params
    from warpsph.config.units import Units
    from warpsph.initial import build_initial
    from warpsph.io.snapshot import snapshot_box

    scene = warpsph.load_scene(SCENES / "sod_3d.yaml")
    params = Params.from_scene(scene)
    particles = build_initial(params).particles
    box_lo, period = params.initial.periodic_box()
    box, shift, periodic = snapshot_box(scene.data, particles.positions)
    assert periodic and np.array_equal(box, period) and np.array_equal(shift, -np.array(box_lo))
    n = particles.count
    data = {
        "positions": particles.positions,
        "velocities": particles.velocities,
        "masses": particles.masses,
        "internal_energy": particles.internal_energy,
        "smoothing_length": particles.smoothing_length,
        "density": np.ones(n),
        "pressure": np.ones(n),
        "particle_id": particles.particle_id,
        "body": None,
    }
    path = tmp_path / "snapshot_00000.hdf5"
    write_snapshot(path, data, 0.0, 3, Units(), scene.data)
    with h5py.File(path, "r") as f:
        x = f["PartType0/Coordinates"][...]
        assert np.array_equal(f["Header"].attrs["BoxSize"], period)
        assert f["Parameters"].attrs["InitialConditions:periodic"] == b"1"
    assert np.all((x >= 0.0) & (x < np.array(period)))
    np.testing.assert_array_equal(read_snapshot(path)["positions"], particles.positions)
