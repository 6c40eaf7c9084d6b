"""Snapshots open in SWIFT's own reader (swiftsimio), with our arrays and units, and its maps work.

A tube and a planet run write snapshots; swiftsimio reads them back as it reads SWIFT's outputs.
Arrays must equal ours (Coordinates up to SWIFT's Header/Shift, the box frame), units must be
the scene's (SI for planets), and a projected mass map must hold the mass in view.
"""

import h5py
import numpy as np
import pytest
from conftest import SCENES

import warpsph
from warpsph.io.snapshot import read_snapshot

sw = pytest.importorskip("swiftsimio")
unyt = pytest.importorskip("unyt")


@pytest.fixture(scope="module")
def tube_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tube") / "run"
    scene = warpsph.load_scene(
        SCENES / "sod.yaml",
        {
            "initial.boundary": "periodic",
            "time.t_end": 0.01,
            "time.output_interval": 0.01,
            "output.vtk": False,
        },
    )
    warpsph.run(scene, out_dir=out)
    return out


@pytest.fixture(scope="module")
def planet_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("planet")
    scene = warpsph.load_scene(
        SCENES / "planet.yaml",
        {
            "initial.bodies": [{"source": "polytrope", "particles": 200, "mass": 1.7507e27, "radius": 7.0e7}],
            "initial.relax.dynamical_times": 0.2,
            "initial.relax.max_dynamical_times": 0.2,
            "initial.relax.cache_dir": str(base / "cache"),
            "time.t_end": 200.0,
            "time.output_interval": 200.0,
            "output.vtk": False,
        },
    )
    warpsph.run(scene, out_dir=base / "run")
    return base / "run"


def _last(out):
    return sorted((out / "snapshots").glob("snapshot_*.hdf5"))[-1]


def test_tube_snapshot_opens_in_swiftsimio(tube_run):
    path = _last(tube_run)
    ours = read_snapshot(path)
    data = sw.load(str(path))
    meta = data.metadata
    # a periodic tube on [-0.6, 0.6]: the box is its period 2 (x_hi - x_lo) = 2.4, not the particle extent
    assert meta.boxsize[0].to_value(meta.units.length) == pytest.approx(2.4, rel=1e-12)
    assert meta.dimension == 1 and meta.n_gas == 800
    assert meta.time.to_value(meta.units.time) == pytest.approx(ours["time"])
    assert meta.cosmology is None
    shift = h5py.File(path)["Header"].attrs["Shift"]
    x = data.gas.coordinates.to_value(meta.units.length)
    np.testing.assert_array_equal(x - shift, ours["positions"])
    assert np.all((x[:, 0] >= 0.0) & (x[:, 0] < 2.4))  # SWIFT's particles live in [0, BoxSize)
    np.testing.assert_array_equal(data.gas.densities.value, ours["density"])
    np.testing.assert_array_equal(data.gas.particle_ids.value, ours["particle_id"])


def test_planet_snapshot_arrays_and_units_equal_ours(planet_run):
    path = _last(planet_run)
    ours = read_snapshot(path)
    data = sw.load(str(path))
    gas = data.gas
    # scene units are SI: swiftsimio finds metres, kilograms and seconds from /Units
    assert gas.coordinates.units == unyt.m
    assert gas.masses.units == unyt.kg
    assert gas.velocities.units == unyt.m / unyt.s
    assert gas.densities.units == unyt.kg / unyt.m**3
    assert gas.internal_energies.units == unyt.m**2 / unyt.s**2
    assert gas.pressures.units == unyt.kg / (unyt.m * unyt.s**2)
    shift = np.asarray(h5py.File(path)["Header"].attrs["Shift"])
    np.testing.assert_array_equal(gas.coordinates.value - shift, ours["positions"])
    for name, key in (
        ("velocities", "velocities"),
        ("masses", "masses"),
        ("smoothing_lengths", "smoothing_length"),
        ("internal_energies", "internal_energy"),
        ("densities", "density"),
        ("pressures", "pressure"),
    ):
        np.testing.assert_array_equal(getattr(gas, name).value, ours[key], err_msg=name)
    # the cgs conversion SWIFT's readers apply: kg/m^3 -> g/cm^3 is 1e-3
    np.testing.assert_allclose(gas.densities.to_value("g/cm**3"), ours["density"] * 1e-3, rtol=1e-12)
    # warpsph's own reader of a finished run sees the same last snapshot
    final = warpsph.load_results(planet_run)["final"]
    np.testing.assert_array_equal(final["positions"], ours["positions"])


def test_projected_mass_map_holds_the_mass_in_view(planet_run):
    from swiftsimio.visualisation.projection import project_gas

    path = _last(planet_run)
    data = sw.load(str(path))
    box = data.metadata.boxsize[:2].to_value(unyt.m)
    resolution = 256
    mass_map = project_gas(data, resolution=resolution, project="masses", parallel=False)
    pixel_area = (box[0] / resolution) * (box[1] / resolution)
    total = float(np.sum(mass_map.to_value(unyt.kg / unyt.m**2))) * pixel_area
    mass = float(np.sum(data.gas.masses.to_value(unyt.kg)))
    # the box holds every particle (twice the farthest one's distance), so all the mass is in view;
    # swiftsimio spreads each kernel's mass over its pixels and normalises it there, so what is left
    # is the rounding of float32 sums over 256^2 pixels (measured 1e-6 to 2e-5; bound 1e-4)
    assert total == pytest.approx(mass, rel=1e-4)
    # a view just holding every particle's kernel (support 2h) sees all of it; one off to the side
    # of the planet, beyond every kernel, sees nothing
    x = data.gas.coordinates.to_value(unyt.m)
    h = data.gas.smoothing_lengths.to_value(unyt.m)
    centre = box[0] / 2.0
    reach = float(np.max(np.abs(x[:, :2] - centre) + 2.0 * h[:, None]))
    edge = data.metadata.boxsize[0]  # region bounds as swiftsimio's own (cosmo) arrays
    for lo, hi, expected in ((centre - reach, centre + reach, mass), (centre + reach, box[0], 0.0)):
        region = [edge * (lo / box[0]), edge * (hi / box[0]), edge * (lo / box[0]), edge * (hi / box[0])]
        view = project_gas(data, resolution=resolution, project="masses", region=region, parallel=False)
        seen = float(np.sum(view.to_value(unyt.kg / unyt.m**2))) * ((hi - lo) / resolution) ** 2
        assert seen == pytest.approx(expected, rel=1e-4, abs=1e-6 * mass)
