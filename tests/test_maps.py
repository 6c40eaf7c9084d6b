"""SPH maps (render/maps.py, Warp kernels) against analytic kernels and conservation of mass, the
map-style movie and its files, and the particle style's colours against its colour bar."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, ndimage

from render.maps import MapGrid, cubic_spline_3d_shape, map_levels, projected_maps, slice_density, surface_density

pv = pytest.importorskip("pyvista")
iio = pytest.importorskip("imageio.v3")
h5py = pytest.importorskip("h5py")

from render.cli import main  # noqa: E402
from render.map_view import (  # noqa: E402
    MASS_IN_VIEW,
    body_ramp,
    choose_field,
    collision_moments,
    colour_image,
    log_level,
)


def projected_kernel_quad(R: float, h: float) -> float:
    """W_2(R, h): the 3-D cubic spline integrated along the line of sight by adaptive quadrature
    (split at the kink r = h), independent of the renderer's table."""
    if R >= 2 * h:
        return 0.0
    zmax = np.sqrt(4 * h * h - R * R)
    kink = [np.sqrt(h * h - R * R)] if R < h else []
    val, _ = integrate.quad(
        lambda z: float(cubic_spline_3d_shape(np.hypot(R, z) / h)),
        0.0,
        zmax,
        points=kink or None,
        epsabs=0.0,
        epsrel=1e-12,
        limit=200,
    )
    return 2.0 * val / h**3


def test_one_particle_map_is_the_projected_kernel():
    # h = 16 pixels: the pixel sum of W_2 is 1/h^2 to ~2e-7 (midpoint rule on a C2 kernel, error
    # ~ (dx/h)^4), and the table's linear interpolation in q^2 (8192 steps) is good to ~1e-8.
    grid = MapGrid.square_pixels((0.0, 0.0), 80.0, 80, 80)
    m, h, pos = 2.5, 16.0, (0.37, -0.21, 3.0)
    sigma = surface_density([pos], [m], [h], grid)
    xc, yc = grid.pixel_centres()
    R = np.hypot(*np.meshgrid(xc - pos[0], yc - pos[1], indexing="ij"))
    sample = np.random.default_rng(1).choice(R.size, 400, replace=False)
    want = np.array([m * projected_kernel_quad(r, h) for r in R.ravel()[sample]])
    got = sigma.ravel()[sample]
    inside = want > 1e-3 * want.max()  # relative error where the kernel is not vanishing
    assert np.max(np.abs(got[inside] / want[inside] - 1.0)) < 1e-6
    assert np.max(np.abs(got - want)) < 1e-6 * want.max()


def test_map_integral_is_the_mass_in_view():
    # A random cloud, h from 0.1 to 10 pixels, some particles wholly outside the field. Each
    # particle whose support (or, when smaller than a pixel, whose position) is inside puts
    # exactly its mass into the map; those outside none. Expected: float64 round-off for the
    # explicitly normalised ones (2h < 16 px) and < 3e-7 for the larger ones; 1e-6 leaves room.
    rng = np.random.default_rng(7)
    grid = MapGrid.square_pixels((0.0, 0.0), 300.0, 300, 200)  # 1 m pixels
    n = 3000
    h = 10.0 ** rng.uniform(-1.0, 1.0, n)
    pos = np.c_[rng.uniform(-125.0, 125.0, n), rng.uniform(-75.0, 75.0, n), rng.normal(0.0, 30.0, n)]
    outside = rng.random(n) < 0.2
    pos[outside, 0] += np.where(pos[outside, 0] > 0, 200.0, -200.0)  # 50 m beyond the edge or more
    m = rng.uniform(0.5, 2.0, n)
    sigma = surface_density(pos, m, h, grid)
    total = sigma.sum() * np.prod(grid.pixel)
    assert total == pytest.approx(m[~outside].sum(), rel=1e-6)
    assert (sigma >= 0).all()


def test_wide_particle_on_a_coarser_level_within_the_stated_error():
    # h = 40 pixels: support radius 80 px > COARSEN_ABOVE = 32, so the particle is evaluated on
    # level 2 (4-pixel cells, radius r = 20 cells) and interpolated bilinearly. Bilinear
    # interpolation of a function sampled every d errs by <= (d^2 / 8) |second derivative| per
    # axis; for the projected spline that is 2.8 / r^2 of its central value (the largest error
    # between the samples, measured 2.48-2.72 / r^2 for r = 4..32; docs/rendering.md). Exact
    # evaluation stays within 1e-6 of the quadrature.
    grid = MapGrid.square_pixels((0.0, 0.0), 240.0, 240, 200)
    m, h, pos = 1.0, 40.0, (3.3, -2.7, 0.0)
    assert map_levels([h], grid).tolist() == [2]
    xc, yc = grid.pixel_centres()
    R = np.hypot(*np.meshgrid(xc - pos[0], yc - pos[1], indexing="ij"))
    sample = np.random.default_rng(2).choice(R.size, 300, replace=False)
    want = np.array([m * projected_kernel_quad(r, h) for r in R.ravel()[sample]])
    peak = m * projected_kernel_quad(0.0, h)
    coarse = surface_density([pos], [m], [h], grid).ravel()[sample]
    exact = surface_density([pos], [m], [h], grid, coarsen_above=None).ravel()[sample]
    assert np.max(np.abs(exact - want)) < 1e-6 * peak
    error = np.max(np.abs(coarse - want)) / peak
    assert 0.5 * 2.8 / 20**2 < error < 2.8 / 20**2  # an interpolation error, within the bound


def test_coarser_levels_keep_the_integral():
    # h from 0.1 to 100 pixels (levels 0 to 3), every support inside the field: each particle
    # puts exactly its mass in. The levels' interpolation carries each level's integral over
    # exactly (bilinear weights of an integer refinement sum to factor^2 per coarse pixel), the
    # coarse deposits are normalised as the fine ones: < 3e-7 (analytic 1/h^2 above 16 cells).
    rng = np.random.default_rng(11)
    grid = MapGrid.square_pixels((0.0, 0.0), 1200.0, 1200, 900)  # 1 m pixels
    n = 2000
    h = 10.0 ** rng.uniform(-1.0, 2.0, n)
    room = np.c_[600.0 - 2.0 * h - 2.0, 450.0 - 2.0 * h - 2.0]
    pos = np.c_[rng.uniform(-1, 1, (n, 2)) * room, rng.normal(0.0, 30.0, n)]
    m = rng.uniform(0.5, 2.0, n)
    assert set(map_levels(h, grid).tolist()) == {0, 1, 2, 3}
    sigma = surface_density(pos, m, h, grid)
    assert sigma.sum() * np.prod(grid.pixel) == pytest.approx(m.sum(), rel=1e-6)
    assert (sigma >= 0).all()


def test_slice_is_the_3d_kernel_at_the_plane():
    grid = MapGrid.square_pixels((0.0, 0.0), 40.0, 40, 40, axis="y")  # the x-z plane at y = 1.5
    m, h, pos = 3.0, 6.0, np.array([[0.3, -2.0, 0.8]])
    rho = slice_density(pos, [m], [h], grid, offset=1.5)
    xc, zc = grid.pixel_centres()
    X, Z = np.meshgrid(xc, zc, indexing="ij")
    r = np.sqrt((X - 0.3) ** 2 + (1.5 + 2.0) ** 2 + (Z - 0.8) ** 2)
    want = m * cubic_spline_3d_shape(r / h) / h**3
    np.testing.assert_allclose(rho, want, rtol=1e-12, atol=1e-15 * want.max())


def test_mass_weighted_mean_of_a_point_array():
    grid = MapGrid.square_pixels((0.0, 0.0), 100.0, 100, 50)
    pos = np.array([[-30.0, 0.0, 0.0], [30.0, 0.0, 5.0], [31.0, 1.0, -5.0]])
    m = np.array([1.0, 2.0, 6.0])
    u = np.array([10.0, 4.0, 8.0])
    sigma, means = projected_maps(pos, m, [5.0, 5.0, 5.0], grid, {"u": u})
    mean = means["u"]
    i_left = np.argmin(np.abs(grid.pixel_centres()[0] + 30.0))
    assert mean[i_left, 25] == pytest.approx(10.0, rel=1e-12)  # one particle: its own value
    overlap = np.abs(grid.pixel_centres()[0] - 30.5) < 1.0
    both = mean[overlap, 24:26]
    assert np.all((both > 4.0) & (both < 8.0))  # a mass-weighted blend of 4 and 8
    assert np.isnan(mean[0, 0]) and sigma[0, 0] == 0.0  # no particle reaches: no mean


# --- two polytropes -------------------------------------------------------------------------------
def polytrope_particles(count: int, centre, seed: int):
    from warpsph.initial.polytrope import build_polytrope, place_particles

    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    x = place_particles(poly, count, seed=seed)
    m = np.full(count, 1.0 / count)
    rho = poly.density(np.linalg.norm(x, axis=1))
    return x + np.asarray(centre), m, 1.2 * (m / rho) ** (1.0 / 3.0)


def two_bodies(separation: float):
    a = polytrope_particles(800, (-separation / 2, 0.0, 0.0), 1)
    b = polytrope_particles(800, (separation / 2, 0.0, 0.0), 2)
    pos, m, h = (np.concatenate(p) for p in zip(a, b, strict=True))
    body = np.repeat([0, 1], 800)
    return pos, m, h, body


@pytest.mark.parametrize(("separation", "regions"), [(4.0, 2), (0.3, 1)])
def test_polytropes_give_bright_regions_in_their_body_colours(separation, regions):
    pos, m, h, body = two_bodies(separation)
    grid = MapGrid.square_pixels((0.0, 0.0), 8.0, 320, 160)
    sigma, _ = projected_maps(pos, m, h, grid)
    body0 = surface_density(pos[body == 0], m[body == 0], h[body == 0], grid)
    # bright: above 1 % of the peak (the n = 2.5 profile falls by ~100 at 0.8 R in projection)
    labels, count = ndimage.label(sigma > 0.01 * sigma.max())
    assert count == regions
    f0 = np.where(sigma > 0, body0 / np.where(sigma > 0, sigma, 1.0), np.nan)
    clim = (1e-4 * sigma.max(), sigma.max())
    level = log_level(sigma, clim)
    rgb = colour_image(np.stack([sigma, body0]), clim, [body_ramp(0), body_ramp(1)], bodies=True)
    rgb = rgb.transpose(1, 0, 2).astype(int)  # (nx, ny, 3) like the maps
    xc = grid.pixel_centres()[0]
    i0, i1 = (int(np.argmin(np.abs(xc - s * separation / 2))) for s in (-1, 1))
    j = grid.shape[1] // 2
    if regions == 2:
        # each centre only its own body's mass: exactly that body's ramp at the level
        for i, b in ((i0, 0), (i1, 1)):
            want = np.round(body_ramp(b)[int(level[i, j] * 255 + 0.5)] * 255).astype(int)
            assert np.all(np.abs(rgb[i, j] - want) <= 1), (rgb[i, j], want)
        assert rgb[i0, j, 2] > rgb[i0, j, 0] + 40  # body 0 blue
        assert rgb[i1, j, 0] > rgb[i1, j, 2] + 40  # body 1 orange
    else:
        # merged: the middle holds both; its colour is the even blend of the two ramps
        mid = int(np.argmin(np.abs(xc)))
        assert 0.35 < f0[mid, j] < 0.65
        k = int(level[mid, j] * 255 + 0.5)
        blend = f0[mid, j] * body_ramp(0)[k] + (1 - f0[mid, j]) * body_ramp(1)[k]
        assert np.all(np.abs(rgb[mid, j] - blend * 255) <= 4)


# --- field of view and moments -----------------------------------------------------------------------
def test_field_keeps_99_percent_of_the_mass_and_follows_smoothly():
    rng = np.random.default_rng(3)
    frames = []
    for k in range(30):  # a cloud drifting along x and expanding, 0.5 % of it far away
        p = rng.normal(size=(2000, 3)) * (1.0 + 0.1 * k) + [0.5 * k, 0.0, 0.0]
        p[:10] *= 50.0
        frames.append((p, np.full(2000, 1.0), np.full(2000, 0.05)))
    for follow in (True, False):
        field = choose_field(frames, ("z", "y"), (400, 300), follow=follow)
        assert field.min_mass_in_view >= MASS_IN_VIEW
        widths = np.array([g[0].x_edges[-1] - g[0].x_edges[0] for g in field.grids])
        if follow:
            assert widths[0] < 0.6 * widths[-1]  # zooms out with the cloud
            assert np.max(np.abs(np.diff(np.log(widths)))) < 0.1  # smoothly
        else:
            assert np.all(widths == widths[0])
        for xy, xz in field.grids:  # the two panels share x and the pixel size
            np.testing.assert_array_equal(xy.x_edges, xz.x_edges)


def test_collision_moments_from_diagnostics():
    # a toy separation: approach to 4 at t = 2, open to 6 at t = 5, fall back
    t = np.linspace(0.0, 10.0, 41)
    d = np.where(t < 2.0, 6.0 - t, 4.0 + 2.0 * np.sin((t - 2.0) * np.pi / 6.0))
    rows = [
        dict(
            time=ti,
            centre_x_body0=0.0,
            centre_y_body0=0.0,
            centre_z_body0=0.0,
            centre_x_body1=di,
            centre_y_body1=0.0,
            centre_z_body1=0.0,
        )
        for ti, di in zip(t, d, strict=True)
    ]
    got = collision_moments(rows)
    assert got["contact"] == pytest.approx(2.0)  # the first closest approach
    assert got["max_separation"] == pytest.approx(5.0)  # the widest after it (sin peak)
    assert got["end"] == 10.0
    assert collision_moments([{k: v for k, v in r.items() if "body1" not in k} for r in rows]) == {}


# --- particle style colours ------------------------------------------------------------------------
def test_particle_style_colours_follow_the_colour_bar_in_every_frame():
    """Spheres at the range's ends and middle take the bar's colours, also after the values
    change between frames (they used to keep the first frame's colours)."""
    from render.colors import ColorScale
    from render.framing import fit_camera
    from render.scene3d import FrameRenderer

    pts = np.array([[-2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    scale = ColorScale("density", True, (1.0, 1e4), "plasma")
    cam = fit_camera(np.array([[-3.0, -1.0, -1.0], [3.0, 1.0, 1.0]]), (320, 160), "top")
    renderer = FrameRenderer((320, 160), cam, scale, "density", mode="spheres")
    try:
        for values in ([1.0, 1e2, 1e4], [1e4, 1.0, 1e2]):
            img = renderer.render(pts, np.array(values), np.full(3, 0.8), "t").astype(int)
            row = img[80, : int(0.8 * 320)]  # left of the colour bar
            lit = np.flatnonzero(row.sum(axis=1) > 40)
            runs = np.split(lit, np.flatnonzero(np.diff(lit) > 1) + 1)
            assert len(runs) == 3
            centres = [row[r[len(r) // 2]] for r in runs]
            for got, want in zip(centres, scale.rgb(np.array(values)).astype(int), strict=True):
                # the splat's centre faces the viewer: its colour is the table's, to a few levels
                assert np.all(np.abs(got - want) <= 8), (got, want)
    finally:
        renderer.close()


# --- the map-style command -------------------------------------------------------------------------
def test_map_movie_stills_and_map_files(tmp_path):
    import imageio_ffmpeg
    from test_render import N_FRAMES, make_collision_output

    out = make_collision_output(tmp_path / "run")
    assert main([str(out), "--size", "320x180", "--no-progress", "--panels", "xy,xz"]) == 0
    reader = imageio_ffmpeg.read_frames(str(out / "movie.mp4"))
    meta = reader.__next__()
    assert tuple(meta["size"]) == (320, 180)
    frames = [np.frombuffer(f, np.uint8).reshape(180, 320, 3) for f in reader]
    assert len(frames) == N_FRAMES
    maps = sorted((out / "maps").glob("map_*.hdf5"))
    assert len(maps) == N_FRAMES and len(list((out / "stills").iterdir())) == 3
    with h5py.File(maps[-1]) as f:
        sigma = f["surface_density"][()]
        nx, ny = sigma.shape
        assert f["x_edges"].shape == (nx + 1,) and f["y_edges"].shape == (ny + 1,)
        assert f.attrs["projection_axis"] == "z" and f.attrs["surface_density_unit"] == "kg/m^2"
        assert f.attrs["time"] == pytest.approx(3 * 3600.0)
        area = np.diff(f["x_edges"][()])[0] * np.diff(f["y_edges"][()])[0]
        # the follow camera keeps >= 99 % of the 400 x 1e20 kg in view
        assert 0.99 * 4e22 <= sigma.sum(dtype=np.float64) * area <= 4e22 * (1 + 1e-6)
        f0, f1 = f["mass_fraction_body0"][()], f["mass_fraction_body1"][()]
        has = sigma > 0
        np.testing.assert_allclose(f0[has] + f1[has], 1.0, atol=1e-6)
        assert "projection_y" in f and f["projection_y"].attrs["image_axes"] == "x,z"


def _bad_outputs(tmp_path):
    import shutil

    from test_render import make_collision_output

    out = {}
    run = make_collision_output(tmp_path / "missing", n=40, frames=3)
    (run / "frames" / "frame_00001.vtp").unlink()
    out["missing"] = (run, [], "frame_00001.vtp")
    run = make_collision_output(tmp_path / "truncated", n=40, frames=3)
    path = run / "frames" / "frame_00002.vtp"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    out["truncated"] = (run, [], "frame_00002.vtp")
    run = make_collision_output(tmp_path / "array", n=40, frames=3)
    out["unknown array"] = (run, ["--color-by", "internal_energy", "--style", "maps"], None)
    for style in ("maps", "particles"):  # a run without VTK frames: its snapshots are the frames
        run = make_collision_output(tmp_path / f"snapshot-{style}", n=40, frames=3)
        shutil.rmtree(run / "frames")
        (run / "frames.pvd").unlink()
        path = run / "snapshots" / "snapshot_00002.hdf5"
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
        out[f"truncated snapshot, {style}"] = (run, ["--style", style], "snapshot_00002.hdf5")
    return out


def test_bad_frames_exit_2_one_line_naming_the_file_nothing_written(tmp_path, capsys):
    from warpsph.io.vtk import write_vtp

    cases = _bad_outputs(tmp_path)
    # the third: a frame without the array asked for
    run = cases["unknown array"][0]
    frame = run / "frames" / "frame_00001.vtp"
    write_vtp(frame, np.zeros((3, 3)), dict(mass=np.ones(3), smoothing_length=np.ones(3)), 0.0)
    cases["unknown array"] = (run, cases["unknown array"][1], "frame_00001.vtp")
    for name, (run, extra, names) in cases.items():
        (run / "movie.mp4").write_bytes(b"an older movie")
        code = main([str(run), "--no-progress", "--overwrite", *extra])
        err = capsys.readouterr().err
        assert code == 2, name
        assert err.count("\n") == 1 and err.startswith("render: error:") and names in err, (name, err)
        assert (run / "movie.mp4").read_bytes() == b"an older movie", name
        assert not (run / "maps").exists() and not (run / "stills").exists(), name


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--panels", "xy,ab"], "--panels"),
        (["--panels", "xy,xz,yz"], "--panels"),
        (["--device", "gpu"], "--device"),
        (["--slice-at", "nan"], "--slice-at"),
        (["--style", "cartoon"], "--style"),
        (["--maps", "--no-maps"], "contradict"),
        (["--camera-motion", "wobble"], "--camera-motion"),
    ],
)
def test_bad_map_flags_exit_2_with_one_line(tmp_path, capsys, args, message):
    from test_render import make_collision_output

    out = make_collision_output(tmp_path / "run", n=20, frames=2)
    assert main([str(out), "--no-progress", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("render: error:") and message in err, err
    assert not (out / "maps").exists() and not (out / "movie.mp4").exists()


def test_exact_maps_must_be_a_boolean():
    from render.errors import RenderError
    from render.options import RenderOptions, validate

    assert validate(RenderOptions(exact_maps=True)).exact_maps is True
    with pytest.raises(RenderError, match="exact_maps must be true or false"):
        validate(RenderOptions(exact_maps="yes"))
