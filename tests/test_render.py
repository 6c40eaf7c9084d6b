"""Real off-screen renders of small outputs (no mocks): stills, movies, the 1-D figure, the CLI.

The 3-D output is a real small run of scenes/collision.yaml (2 x 100 particles, 6 frames); other
outputs are made here with the frame/snapshot writers in the layout a run writes (two blobs moving
toward each other, a 1-D Sod tube).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from warpsph.io.vtk import PvdWriter, write_vtp

pv = pytest.importorskip("pyvista")
iio = pytest.importorskip("imageio.v3")
h5py = pytest.importorskip("h5py")

from render.api import FIT_REGION, render_run  # noqa: E402
from render.cli import main  # noqa: E402
from render.colors import BODY_COLORS  # noqa: E402
from render.errors import RenderError  # noqa: E402

N_PER_BODY = 200
N_FRAMES = 6
SIZE = (320, 240)
UNIT_ATTRS = (
    "Unit length in cgs (U_L)",
    "Unit mass in cgs (U_M)",
    "Unit time in cgs (U_t)",
    "Unit current in cgs (U_I)",
    "Unit temperature in cgs (U_T)",
)


# --- outputs in the run layout ------------------------------------------------------------------
def write_snapshot(path: Path, time, arrays: dict, dim=3, units=("m", "kg", "s"), cgs=(100.0, 1000.0, 1.0)):
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        n = len(arrays["Coordinates"])
        hd = f.create_group("Header")
        hd.attrs["Time"] = time
        hd.attrs["Dimension"] = dim
        hd.attrs["NumPart_Total"] = np.array([n, 0, 0, 0, 0, 0], dtype=np.uint64)
        hd.attrs["BoxSize"] = np.ones(3)
        un = f.create_group("Units")
        for key, value in zip(UNIT_ATTRS, (*cgs, 1.0, 1.0), strict=True):
            un.attrs[key] = value
        un.attrs["length_unit"], un.attrs["mass_unit"], un.attrs["time_unit"] = units
        g = f.create_group("PartType0")
        for name, arr in arrays.items():
            g.create_dataset(name, data=arr)
        f.create_group("Parameters").attrs["initial.kind"] = "test"


def make_collision_output(out: Path, n=N_PER_BODY, frames=N_FRAMES, with_body=True, scene="name: test\n"):
    """Two blobs (radius ~R) approaching along x over 3 hours; body 0/1."""
    rng = np.random.default_rng(0)
    R = 6.4e6
    offsets = rng.normal(size=(2 * n, 3)) * 0.35 * R
    body = np.repeat([0, 1], n).astype(np.int32)
    start = np.where(body[:, None] == 0, [-2.0 * R, 0.3 * R, 0.0], [2.0 * R, -0.3 * R, 0.0])
    vel = np.where(body[:, None] == 0, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]) * 2.0e3
    rho = 3000.0 * np.exp(-np.sum(offsets**2, axis=1) / (0.5 * R) ** 2) + 300.0
    pvd = PvdWriter(out / "frames.pvd")
    t_end = 3 * 3600.0
    for k in range(frames):
        t = t_end * k / (frames - 1)
        pos = start + offsets + vel * t
        u = 1e6 * (1 + k) * np.ones(2 * n)
        data = dict(
            density=rho,
            pressure=(2 / 3) * rho * u,
            internal_energy=u,
            velocity=vel,
            mass=np.full(2 * n, 1e20),
            smoothing_length=np.full(2 * n, 0.25 * R),
            particle_id=np.arange(2 * n, dtype=np.int64),
        )
        if with_body:
            data["body"] = body
        frame = out / "frames" / f"frame_{k:05d}.vtp"
        write_vtp(frame, pos, data, t)
        pvd.add(t, frame)
        if k in (0, frames - 1):
            snap = dict(
                Coordinates=pos,
                Velocities=vel,
                Masses=data["mass"],
                SmoothingLengths=data["smoothing_length"],
                InternalEnergies=u,
                Densities=rho,
                Pressures=data["pressure"],
                ParticleIDs=data["particle_id"],
            )
            if with_body:
                snap["BodyIDs"] = body
            write_snapshot(out / "snapshots" / f"snapshot_{k:05d}.hdf5", t, snap)
    (out / "scene.yaml").write_text(scene)
    return out


SOD_SCENE = """\
initial:
  kind: riemann_tube
  left: {density: 1.0, pressure: 1.0, velocity: 0.0}
  right: {density: 0.125, pressure: 0.1, velocity: 0.0}
  interface: 0.0
gas: {gamma: 1.4}
"""


def make_tube_output(out: Path, n=400, t=0.2):
    """A 1-D tube at t: a smoothed Sod-like profile (the figure code does not care if it is right)."""
    x = np.linspace(-0.5, 0.5, n)
    s = 0.5 * (1 + np.tanh(x / 0.02))
    rho, p = 1.0 - 0.875 * s, 1.0 - 0.9 * s
    u = p / (0.4 * rho)
    pos = np.zeros((n, 3))
    pos[:, 0] = x
    vel = np.zeros((n, 3))
    vel[:, 0] = 0.9 * np.exp(-((x / 0.15) ** 2))
    data = dict(
        density=rho,
        pressure=p,
        internal_energy=u,
        velocity=vel,
        mass=np.full(n, 1e-3),
        smoothing_length=np.full(n, 0.005),
        particle_id=np.arange(n, dtype=np.int64),
    )
    write_vtp(out / "frames" / "frame_00000.vtp", pos, data, t)
    PvdWriter(out / "frames.pvd").add(t, out / "frames" / "frame_00000.vtp")
    write_snapshot(
        out / "snapshots" / "snapshot_00000.hdf5",
        t,
        dict(
            Coordinates=pos,
            Velocities=vel,
            Masses=data["mass"],
            SmoothingLengths=data["smoothing_length"],
            InternalEnergies=u,
            Densities=rho,
            Pressures=p,
            ParticleIDs=data["particle_id"],
        ),
        dim=1,
        units=("1", "1", "1"),
        cgs=(1.0, 1.0, 1.0),
    )
    (out / "scene.yaml").write_text(SOD_SCENE)
    return out


@pytest.fixture(scope="module")
def collision(tmp_path_factory):
    """A real (small) run of scenes/collision.yaml: 2 x 100 particles approaching each other
    until just before contact, 6 frames."""
    import warpsph

    root = Path(__file__).resolve().parents[1]
    scene = warpsph.load_scene(
        root / "scenes" / "collision.yaml",
        {
            "initial.bodies": [{"particles": 100}, {"particles": 100}],
            "initial.relax.dynamical_times": 1.0,
            "initial.relax.max_dynamical_times": 1.0,
            "initial.relax.cache_dir": str(tmp_path_factory.mktemp("relaxed")),
            "time.t_end": 2500.0,
            "time.output_interval": 500.0,
            "render": None,
        },
    )
    out = tmp_path_factory.mktemp("collision") / "run"
    warpsph.run(scene, out_dir=out)
    return out


@pytest.fixture(scope="module")
def rendered(collision, tmp_path_factory):
    """First and last frame coloured by body, as stills, via the library call."""
    res = render_run(
        collision,
        make_movie=False,
        still_frames=[0, -1],
        color_by="body",
        size=SIZE,
        style="particles",
        progress=False,
        overwrite=True,
    )
    return res


def particle_region(img: np.ndarray) -> np.ndarray:
    """The part of the image the particles are framed into (no colour bar, no time label)."""
    h, w = img.shape[:2]
    x0, x1, y0, y1 = FIT_REGION
    return img[int((1 - y1) * h) : int((1 - y0) * h), int(x0 * w) : int(x1 * w), :3].astype(np.int32)


# --- runs without VTK frames: the snapshots are the frames -----------------------------------------
def snapshots_only_copy(run: Path, dest: Path) -> Path:
    """``run`` as a run with ``output.vtk: false`` leaves it: everything but the VTK frames."""
    import shutil

    shutil.copytree(run, dest, ignore=shutil.ignore_patterns("frames", "frames.pvd"))
    return dest


def test_snapshot_frames_hold_the_vtk_frames_values(collision, tmp_path):
    from render.output import RunOutput

    vtk, snap = RunOutput(collision), RunOutput(snapshots_only_copy(collision, tmp_path / "novtk"))
    assert snap.vtk_frames == [] and len(snap.frames) == len(vtk.frames) == N_FRAMES
    for i in range(N_FRAMES):
        a, b = vtk.read_frame(i), snap.read_frame(i)
        assert b.time == a.time and sorted(b.arrays) == sorted(a.arrays)
        for name in a.arrays:  # both written from the same arrays in the same units: bit for bit
            np.testing.assert_array_equal(b.arrays[name].reshape(a.arrays[name].shape), a.arrays[name], err_msg=name)
        # Coordinates are stored as position + Shift (float64) and read back as Coordinates - Shift:
        # two roundings of a number of size |x| + Shift, each at most half an ulp of it
        with h5py.File(snap.frames[i][1]) as f:
            shift = f["Header"].attrs["Shift"]
        bound = np.spacing(np.abs(a.points) + shift)
        assert np.all(np.abs(b.points - a.points) <= bound)


def test_run_without_vtk_frames_renders_the_same_maps(collision, tmp_path):
    """The maps (OUT/maps, float32) of a snapshots-only run equal those of its VTK frames.

    The only difference in the input is the position round trip through Header/Shift, at most
    one ulp of |x| + Shift (above), about 1e-15 of the bodies' size: the maps, smooth in the
    positions (the kernel and its pixel normalisation are continuous), move by about that ratio
    of the particle size h, far below the float32 rounding of the stored maps (2^-24 relative).
    So each stored value may differ by its last float32 bit: rtol 2^-23. The last body's mass
    fraction is 1 minus the others' (MapMovie.layers), so where it is near 0 a float64 rounding
    of 1 is all of it: an absolute floor of 2^-23 of each layer's largest value (1 for a
    fraction) covers that, and the float32 bit of Sigma itself."""
    snap = snapshots_only_copy(collision, tmp_path / "novtk")
    vtk = tmp_path / "vtk"
    import shutil

    shutil.copytree(collision, vtk)
    args = ["--maps", "--size", "240x160", "--no-progress", "--panels", "xy,xz"]
    assert main([str(vtk), *args]) == 0 and main([str(snap), *args]) == 0
    a_maps, b_maps = sorted((vtk / "maps").glob("*.hdf5")), sorted((snap / "maps").glob("*.hdf5"))
    assert [p.name for p in b_maps] == [p.name for p in a_maps] and len(a_maps) == N_FRAMES
    compared = 0
    for pa, pb in zip(a_maps, b_maps, strict=True):
        with h5py.File(pa) as fa, h5py.File(pb) as fb:

            def check(ga, gb):
                nonlocal compared
                assert sorted(gb.keys()) == sorted(ga.keys())
                for name, ds in ga.items():
                    if isinstance(ds, h5py.Group):
                        check(ds, gb[name])
                        continue
                    x, y = ds[()], gb[name][()]
                    both = np.isfinite(x)
                    np.testing.assert_array_equal(np.isfinite(y), both, err_msg=f"{pa.name} {name}")
                    top = np.abs(x[both]).max()
                    np.testing.assert_allclose(
                        y[both], x[both], rtol=2.0**-23, atol=2.0**-23 * top, err_msg=f"{pa.name} {name}"
                    )
                    compared += int(both.sum())
                assert gb.attrs["time"] == ga.attrs["time"]
                assert gb.attrs["frame"].startswith("snapshot_") and ga.attrs["frame"].startswith("frame_")

            check(fa, fb)
    assert compared > N_FRAMES * 240 * 80


# --- 3-D renders ----------------------------------------------------------------------------------
def test_still_not_blank_and_shows_both_bodies(rendered):
    assert [p.name for p in rendered.stills] == ["still_00000.png", "still_00005.png"]
    img = iio.imread(rendered.stills[0])
    assert img.shape[:2] == (SIZE[1], SIZE[0])
    region = particle_region(img)
    # A blank render is one flat colour: std 0 and 1 distinct colour. Shaded spheres give a broad
    # spread (std of tens of grey levels) and hundreds of colours; 10 and 100 leave wide room.
    assert region.std() > 10
    colours = np.unique(region.reshape(-1, 3), axis=0)
    assert len(colours) > 100
    background = region[0, 0]
    covered = np.any(np.abs(region - background) > 30, axis=-1).mean()
    assert 0.01 < covered < 0.9
    # Both body colours present (blue-ish body 0, orange body 1; shading darkens sphere edges).
    r, b = region[..., 0], region[..., 2]
    blue = (b > r + 60) & (b > 80)
    orange = (r > b + 80) & (r > 120)
    assert blue.sum() > 200 and orange.sum() > 200, (blue.sum(), orange.sum())
    assert BODY_COLORS == ["#3d8bfd", "#ff8c1a"]


def test_frames_of_moving_run_differ(rendered):
    first, last = (particle_region(iio.imread(p)) for p in rendered.stills)
    changed = np.any(np.abs(first - last) > 30, axis=-1).mean()
    assert changed > 0.02  # the bodies moved by about their own size


def test_movie_decodes_to_frames_at_size(collision, tmp_path):
    import imageio_ffmpeg

    movie = tmp_path / "m.mp4"
    code = main(
        [
            str(collision),
            "--movie",
            str(movie),
            "--size",
            f"{SIZE[0]}x{SIZE[1]}",
            "--fps",
            "10",
            "--no-progress",
            "--color-by",
            "density",
        ]
    )
    assert code == 0
    reader = imageio_ffmpeg.read_frames(str(movie))
    meta = reader.__next__()
    assert tuple(meta["size"]) == SIZE
    assert meta["fps"] == pytest.approx(10)
    frames = [np.frombuffer(f, np.uint8).reshape(SIZE[1], SIZE[0], 3) for f in reader]
    assert len(frames) == N_FRAMES
    assert particle_region(frames[0]).std() > 10
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1


def test_gif_fallback_when_mp4_unavailable(collision, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WARPSPH_RENDER_NO_MP4", "1")
    movie = tmp_path / "m.mp4"
    code = main([str(collision), "--movie", str(movie), "--size", "160x120", "--no-progress", "--mode", "points"])
    assert code == 0
    assert not movie.exists()
    gif = tmp_path / "m.gif"
    frames = iio.imread(gif, index=None)
    assert frames.shape[:3] == (N_FRAMES, 120, 160)
    assert "GIF" in capsys.readouterr().err


def test_default_command_gives_movie_and_stills_and_refuses_overwrite(tmp_path):
    out = make_collision_output(tmp_path / "run", n=60, frames=3)
    cmd = [sys.executable, "-m", "render", str(out), "--size", "160x120", "--no-progress"]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=Path(__file__).parents[1])
    assert done.returncode == 0, done.stderr
    assert (out / "movie.mp4").stat().st_size > 0
    assert sorted(p.name for p in (out / "stills").iterdir()) == [
        "still_00000.png",
        "still_00001.png",
        "still_00002.png",
    ]
    before = (out / "movie.mp4").read_bytes()

    again = subprocess.run(cmd, capture_output=True, text=True, cwd=Path(__file__).parents[1])
    assert again.returncode == 2
    assert again.stderr.strip().count("\n") == 0 and "exists" in again.stderr and "--overwrite" in again.stderr
    assert (out / "movie.mp4").read_bytes() == before
    assert main([str(out), "--size", "160x120", "--no-progress", "--overwrite", "--mode", "points"]) == 0


def test_scene_render_section(tmp_path):
    scene = "render:\n  movie: anim.gif\n  size: 160x120\n  color_by: body\n  fps: 5\n"
    out = make_collision_output(tmp_path / "run", n=60, frames=3, scene=scene)
    assert main([str(out), "--no-progress"]) == 0
    frames = iio.imread(out / "anim.gif", index=None)
    assert frames.shape[:3] == (3, 120, 160)
    assert not (out / "stills").exists()  # the section asked for a movie only


def test_resolved_render_section_and_flags_per_key(tmp_path):
    """The simulator's hook passes the resolved section's values as flags; flags win key by key."""
    scene = "render: {movie: true, stills: true, color_by: body, size: 160x120, fps: 5}\n"
    out = make_collision_output(tmp_path / "run", n=60, frames=3, scene=scene)
    args = [str(out), "--color-by", "body", "--size", "160x120", "--fps", "5", "--stills", "--no-progress"]
    assert main(args) == 0
    assert (out / "movie.mp4").exists() and len(list((out / "stills").iterdir())) == 3
    other = tmp_path / "other.mp4"
    assert main([str(out), "--movie", str(other), "--no-stills", "--no-progress", "--mode", "points"]) == 0
    assert other.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{missing}"], "no such output folder"),
        (["{empty}"], "no frames"),
        (["{run}", "--size", "big"], "--size"),
        (["{run}", "--size", "161x120", "--movie", "{tmp}/x.mp4"], "even"),
        (["{run}", "--fps", "-3"], "--fps"),
        (["{run}", "--color-by", "temperature"], "--color-by"),
        (["{nobody}", "--color-by", "body", "--stills"], "no such array"),
        (["{run}", "--movie", "{tmp}/x.avi"], ".mp4 or .gif"),
        (["{run}", "--clim", "5,1"], "--clim"),
        (["{run}", "--still-frames", "0,99"], "out of range"),
        (["{run}", "--bogus"], "unrecognized"),
    ],
)
def test_bad_arguments_one_line_exit_2(tmp_path, collision, capsys, args, message):
    (tmp_path / "empty").mkdir()
    nobody = tmp_path / "nobody"
    if "{nobody}" in args:
        make_collision_output(nobody, n=30, frames=2, with_body=False)
    subst = dict(
        missing=str(tmp_path / "missing"),
        empty=str(tmp_path / "empty"),
        run=str(collision),
        nobody=str(nobody),
        tmp=str(tmp_path),
    )
    argv = [a.format(**subst) for a in args] + ["--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("render: error:"), err
    assert message in err, err
    assert "Traceback" not in err


# --- 1-D -----------------------------------------------------------------------------------------
def test_sod_figure_four_panels(tmp_path):
    out = make_tube_output(tmp_path / "tube")
    assert main([str(out)]) == 0
    png = out / "profiles.png"
    img = iio.imread(png)
    assert img.shape[0] > 500 and img.shape[1] > 500

    from render.profiles import profiles_figure

    path, fig = profiles_figure(out, tmp_path / "again.png")
    assert path.exists()
    axes = fig.get_axes()
    assert len(axes) == 4
    labels = [ax.get_ylabel() for ax in axes]
    assert labels == ["density", "pressure", "internal energy", "velocity"]
    assert "t = 0.200" in fig._suptitle.get_text()
    try:
        import warpsph.verify.exact.riemann  # noqa: F401
    except ImportError:
        n_lines = 1
    else:
        n_lines = 2  # SPH markers and the exact solution
    for ax in axes:
        assert len(ax.get_lines()) == n_lines
    # The exact density at t = 0.2 spans the left state down to the right state.
    if n_lines == 2:
        exact_rho = axes[0].get_lines()[1].get_ydata()
        assert exact_rho.max() == pytest.approx(1.0) and exact_rho.min() == pytest.approx(0.125)
    assert main([str(out)]) == 2  # refuses to overwrite profiles.png


def test_sod_figure_without_riemann_scene(tmp_path):
    out = make_tube_output(tmp_path / "tube")
    (out / "scene.yaml").write_text("initial: {kind: lattice}\n")
    from render.profiles import profiles_figure

    _, fig = profiles_figure(out)
    assert all(len(ax.get_lines()) == 1 for ax in fig.get_axes())


def test_1d_movie_flag_is_refused_but_scene_section_is_not(tmp_path, capsys):
    out = make_tube_output(tmp_path / "tube")
    assert main([str(out), "--movie", str(tmp_path / "m.mp4")]) == 2
    assert "1-D" in capsys.readouterr().err
    # The resolved scene of a tube may carry the default render section (movie: true).
    section = "render: {movie: true, stills: true, color_by: density, size: 1280x720, fps: 24}\n"
    (out / "scene.yaml").write_text(SOD_SCENE + section)
    res = render_run(out)
    assert res.profiles == out / "profiles.png" and res.movie is None
    with pytest.raises(RenderError, match="exists"):
        render_run(out)


# --- labels -----------------------------------------------------------------------------------------
def test_unit_labels_and_time_format():
    from render.units import TimeFormatter, Units

    si = Units("m", "kg", "s")
    assert si.label("density") == "density [kg/m^3]"
    assert si.label("pressure") == "pressure [Pa]"
    assert si.label("internal_energy") == "internal energy [J/kg]"
    assert si.label("velocity") == "velocity [m/s]"
    assert Units("cm", "g", "s").label("pressure") == "pressure [g/(cm s^2)]"
    assert Units().label("density") == "density"
    assert TimeFormatter("s", 3 * 3600)(4428.0) == "t = 1.23 h"
    assert TimeFormatter("s", 60)(12.5) == "t = 12.5 s"
    assert TimeFormatter("s", 1800)(600) == "t = 10.0 min"
    assert TimeFormatter("s", 10 * 86400)(2.5 * 86400) == "t = 2.5 d"
    assert TimeFormatter("1", 0.2)(0.2) == "t = 0.200"


@pytest.mark.parametrize("size, panels", [("64x64", "xy"), ("130x480", "xy,xz")])
def test_window_too_narrow_for_the_map_panels_is_refused(collision, tmp_path, size, panels, capsys):
    """The colour bar keeps its 120-pixel column and each map panel needs 8 pixels beside it: a
    narrower window is bad input (exit 2, one line naming --size and the width needed), not a
    traceback from a map grid of negative width; nothing is written."""
    out = tmp_path / "run"
    shutil.copytree(collision, out)
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    code = main([str(out), "--size", size, "--panels", panels, "--no-progress", "--movie", str(out / "movie.mp4")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"--size {size}" in err and "at least" in err, err
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
