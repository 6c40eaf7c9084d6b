"""The registries of initial-condition kinds (params.py's initial dataclasses, initial/kinds.py's builders),
verifications (verify/registry.py) and output formats (io/outputs.py): each covers exactly the choices the
schema allows, and what an entry says agrees with what the code does with that scene."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import SCENES

import warpsph
from warpsph.config.params import INITIAL_PARAMS, OPEN_BOX, OutputParams, Params, VerificationParams
from warpsph.config.preflight import particle_count
from warpsph.config.scene import SCHEMA, load_scene
from warpsph.config.scheme import HydroScheme
from warpsph.errors import SceneError
from warpsph.initial import build_initial
from warpsph.initial.kinds import BUILDERS
from warpsph.initial.smoothing import initial_smoothing_length
from warpsph.io.outputs import OUTPUT_FORMATS
from warpsph.io.run_folder import RUN_LAYOUT
from warpsph.verify.registry import VERIFICATIONS, verification_of

SHIPPED = sorted(p.name for p in SCENES.glob("*.yaml"))
#: small, quick versions of the kinds that are built without relaxation
SMALL = {"initial.particles": 1000}


def test_every_initial_kind_has_one_entry_and_one_params_dataclass():
    kinds = set(SCHEMA.keys["initial"].variants)
    assert set(BUILDERS) == kinds == set(INITIAL_PARAMS)
    for name, cls in INITIAL_PARAMS.items():
        assert cls.dimension in (1, 2, 3)


@pytest.mark.parametrize("file", SHIPPED)
def test_a_shipped_scenes_kind_entry_agrees_with_the_scene(file):
    """Dimension and periodic box as the configuration and the scheme know them."""
    scene = load_scene(SCENES / file)
    params = Params.from_scene(scene)
    assert params.initial.dimension == scene.dimension == params.dimension
    scheme = HydroScheme.from_params(params, 1000, params.dimension)
    assert params.initial.periodic_box() == (scheme.box_lo, scheme.period)
    n, key = particle_count(params)
    assert n > 0 and key.startswith("initial.")


@pytest.mark.parametrize("overrides", [{}, {"initial.boundary": "periodic"}, {"initial.particles": 137}])
def test_a_tubes_count_and_box_are_those_it_builds(overrides):
    scene = load_scene(SCENES / "sod.yaml", overrides)
    params = Params.from_scene(scene)
    setup = build_initial(params)
    assert particle_count(params)[0] == setup.particles.count
    lo, period = params.initial.periodic_box()
    if params.initial.boundary == "periodic":
        x = setup.particles.positions[:, 0]
        assert period[0] > 0 and np.all((x >= lo[0]) & (x < lo[0] + period[0]))
    else:
        assert (lo, period) == OPEN_BOX


@pytest.mark.parametrize(
    "file, particles",
    [("sedov.yaml", 1000), ("sedov.yaml", 1728), ("sod_3d.yaml", 20000), ("evrard.yaml", 1000), ("evrard.yaml", 3000)],
)
def test_a_3d_kinds_count_estimates_what_it_builds_and_h_follows_eta(file, particles):
    """The preflight's count is the cubic lattice's exactly (sedov, a whole cube asked for) and
    within 10 % of what the lattices that must tile a box (sod_box) or the stretched sphere
    (evrard) hold; every particle starts with h = eta (m / rho)^(1/3) of its own density, the
    lattice spacing on a lattice."""
    scene = load_scene(SCENES / file, {"initial.particles": particles})
    params = Params.from_scene(scene)
    built = build_initial(params).particles
    estimate = particle_count(params)[0]
    if params.initial.kind == "sedov_blast":
        assert built.count == estimate
    else:
        assert abs(built.count / estimate - 1.0) < 0.1
    if params.initial.kind == "evrard_sphere":
        init = params.initial
        r = np.linalg.norm(built.positions, axis=1)
        rho = init.mass / (2.0 * np.pi * init.radius**2 * r)
        expected = params.hydro.smoothing.eta * (built.masses / rho) ** (1.0 / 3.0)
        np.testing.assert_allclose(built.smoothing_length, expected, rtol=1e-9)
    else:
        # on a lattice each particle's m / rho is its cell's volume
        spacing = np.unique(np.round(built.smoothing_length / params.hydro.smoothing.eta, 12))
        assert 1 <= len(spacing) <= 2
    if params.initial.kind == "sod_box":
        lo, period = params.initial.periodic_box()
        assert np.all(built.positions >= np.array(lo)) and np.all(built.positions < np.array(lo) + np.array(period))


@pytest.mark.parametrize("d", [1, 2, 3])
def test_initial_smoothing_length_is_eta_times_the_mean_spacing(d):
    rng = np.random.default_rng(d)
    m, rho, eta = rng.uniform(0.1, 2.0, 50), rng.uniform(0.1, 9.0, 50), rng.uniform(1.0, 2.0)
    h = initial_smoothing_length(eta, m, rho, dimension=d)
    np.testing.assert_allclose((h / eta) ** d * rho, m, rtol=1e-12)
    assert initial_smoothing_length(eta, spacing=0.25) == eta * 0.25


def test_every_verification_has_one_entry_and_the_scene_applies_it_as_the_entry_says():
    """Each verification.exact is accepted exactly for the kinds its entry names."""
    assert (
        set(VERIFICATIONS)
        == set(SCHEMA.keys["verification"].keys["exact"].choices)
        == set(VerificationParams.APPLIES_TO)
    )
    per_kind = {
        "riemann_tube": "sod.yaml",
        "sod_box": "sod_3d.yaml",
        "sedov_blast": "sedov.yaml",
        "evrard_sphere": "evrard.yaml",
    }
    for exact, entry in VERIFICATIONS.items():
        assert entry.scores_on in ("final", "outputs")
        for kind, file in per_kind.items():
            overrides = {"verification.exact": exact}
            if kind in entry.applies_to:
                params = Params.from_scene(load_scene(SCENES / file, overrides))
                assert verification_of(params) is entry
            else:
                with pytest.raises(SceneError, match=rf"verification\.exact: {exact} applies to initial\.kind"):
                    load_scene(SCENES / file, overrides)
    assert verification_of(Params.from_scene(load_scene(SCENES / "planet.yaml"))) is None


def test_the_output_formats_are_the_output_sections_switches():
    names = [f.name for f in OUTPUT_FORMATS]
    assert sorted(names) == sorted(f.name for f in dataclasses.fields(OutputParams))
    for fmt in OUTPUT_FORMATS:
        assert fmt.folder in RUN_LAYOUT.folders


@pytest.mark.parametrize("vtk, snapshots", [(True, False), (False, True), (False, False)])
def test_a_run_writes_the_files_of_its_enabled_formats_only(tmp_path, vtk, snapshots):
    scene = load_scene(
        SCENES / "sod.yaml",
        {
            "time.t_end": 0.02,
            "time.output_interval": 0.01,
            "initial.particles": 100,
            "output.vtk": vtk,
            "output.snapshots": snapshots,
        },
    )
    out = tmp_path / "out"
    result = warpsph.run(scene, out_dir=out)
    assert result.summary["status"] == "completed" and "l1_errors" in result.summary
    frames = sorted((out / "frames").glob("frame_*.vtp")) if (out / "frames").exists() else []
    snaps = sorted((out / "snapshots").glob("snapshot_*.hdf5")) if (out / "snapshots").exists() else []
    assert len(frames) == (3 if vtk else 0) and (out / "frames.pvd").exists() == vtk
    assert len(snaps) == (3 if snapshots else 0)
    assert (out / "diagnostics.csv").read_text().count("\n") == 4  # the header and three outputs


@pytest.mark.parametrize(
    "overrides", [{}, {"hydro.conductivity": {"alpha_u": 1.0}}, {"hydro.viscosity.switch": "cullen_dehnen"}]
)
def test_a_relaxed_planets_cache_key_records_the_hydro_section_as_the_scene_has_it(overrides):
    """Cache entries are named by a hash of this text: built from the typed parameters it must
    be the scene's own section key for key, or every entry made before would be missed."""
    import json

    from warpsph.initial.planets import cache_key_text, load_body

    scene = load_scene(SCENES / "planet.yaml", {"initial.bodies": [{"particles": 100}], **overrides})
    params = Params.from_scene(scene)
    key = json.loads(cache_key_text(params, load_body(params, 0)))
    hydro = json.loads(json.dumps(scene["hydro"]))
    hydro["smoothing"].pop("length", None)  # adaptive h: the length does not enter the relaxation
    assert key["hydro"] == hydro and key["G"] == scene["gravity"]["G"]
    assert key["precision"] == scene["scene"]["precision"]
