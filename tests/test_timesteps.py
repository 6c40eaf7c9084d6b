"""Individual time steps (warpsph/integrate/timesteps.py): the one-bin limit is the global leapfrog bit for
bit, a resumed run equals an uninterrupted one, momentum and energy behave as the integrator's
order says, and scenes the scheme cannot run are refused."""

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SCENES
from helpers import stop_at

import warpsph
from warpsph.errors import Interrupted
from warpsph.io.snapshot import read_snapshot
from warpsph.results import load_results

QUIET = {"output.vtk": False, "render.movie": False, "render.stills": False}
M_BODY, V_ESC, R_BODY = 1.7507e27, 5.78e4, 7.0e7  # kg, m/s, m: the lab planet's mass, sqrt(2 G M / R) and radius


def planet(**extra):
    return warpsph.load_scene(
        SCENES / "planet.yaml", {"time.t_end": 1000.0, "time.output_interval": 500.0, "output.vtk": False, **extra}
    )


def collision(**extra):
    return warpsph.load_scene(
        SCENES / "collision.yaml", {"time.t_end": 1500.0, "time.output_interval": 750.0, **QUIET, **extra}
    )


def final_arrays(out):
    final = load_results(out)["final"]
    return {k: np.asarray(v) for k, v in final.items() if isinstance(v, np.ndarray)}


@pytest.fixture(scope="module")
def one_bin_planets(tmp_path_factory):
    """The planet for 1000 s with global steps and with individual steps in one bin (time_bins 2
    leaves no bin below the block, SPARE_BINS = 2: the block is the smallest limit and every
    particle is in bin 0), gravity per particle step and once per block, with each particle's own
    kicks (pairwise kicks recompute the pairs at each block's start: not the global step's
    operations, tested below for what they conserve). All start from the
    cached relaxed planet (a relaxation in the same process would give the first run the
    unrounded state of the relaxation, the others the one read back)."""
    from warpsph.initial.planets import planets_setup

    planets_setup(planet())
    outs = {}
    for key, extra in (
        ("global", {}),
        ("particle", {"integrator.gravity_steps": "particle"}),
        ("block", {"integrator.gravity_steps": "block"}),
    ):
        outs[key] = tmp_path_factory.mktemp(key) / "run"
        timesteps = (
            {"integrator.timesteps": "global"}
            if key == "global"
            else {"integrator.timesteps": "individual", "integrator.time_bins": 2, "integrator.hydro_kicks": "particle"}
        )
        warpsph.run(planet(**timesteps, **extra), out_dir=outs[key])
    return outs


@pytest.mark.parametrize("gravity_steps", ["particle", "block"])
def test_one_bin_is_the_global_leapfrog(one_bin_planets, gravity_steps):
    """With one bin the step must be the global leapfrog's operation for operation, with gravity
    for the active particles at every substep and with gravity once per block (its g_old is then
    the previous step's gravity, F = hydro + g is summed as in the global step, and the block-end
    term (T/2 - dt_i/2)(g_new - g_old) vanishes with dt_i = T). Gravity once per block is
    evaluated N times per block, at each block's end, and once at the start."""
    outs = one_bin_planets
    a, b = final_arrays(outs["global"]), final_arrays(outs[gravity_steps])
    assert a.keys() == b.keys() and len(a) >= 4
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    sa, sb = (load_results(outs[m])["summary"] for m in ("global", gravity_steps))
    assert sa["steps"] == sb["steps"] and sb["substeps"] == sb["steps"]
    if gravity_steps == "block":
        assert sb["gravity_evaluations_per_particle"] == sb["steps"] + 1


def test_one_bin_split_gravity_is_held_gravity(tmp_path):
    """With one bin every particle's kicks are the block's ends, where split gravity gives what
    held gravity gives: T/2 g_old opening, T/2 g_new closing (the split kicks' extra terms
    (T/2 - dt_i/2) g and the prediction's (t - T/2 - lag) g vanish with dt_i = T, t = T). So with
    pairwise kicks the two must agree bit for bit, which checks the split kicks' weights."""
    from warpsph.initial.planets import planets_setup

    planets_setup(planet())
    outs = {}
    for mode in ("block", "split"):
        outs[mode] = tmp_path / mode
        warpsph.run(
            planet(
                **{
                    "integrator.timesteps": "individual",
                    "integrator.time_bins": 2,
                    "integrator.hydro_kicks": "pairwise",
                    "integrator.gravity_steps": mode,
                }
            ),
            out_dir=outs[mode],
        )
    a, b = final_arrays(outs["block"]), final_arrays(outs["split"])
    assert a.keys() == b.keys() and len(a) >= 4
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_one_bin_with_a_viscosity_switch_is_the_global_leapfrog(tmp_path):
    """The switch's alpha_i advances over each particle's own step (the step that ended at the
    substep); with one bin that is the global step, so the lab tube with the Morris & Monaghan
    switch (scenes/sod_best.yaml) must come out bit for bit as with global steps (own kicks, as above)."""
    outs = {}
    for mode, bins in (("global", 12), ("individual", 2)):
        outs[mode] = tmp_path / mode
        kicks = {"integrator.hydro_kicks": "particle"} if mode == "individual" else {}
        scene = warpsph.load_scene(
            SCENES / "sod_best.yaml", {"integrator.timesteps": mode, "integrator.time_bins": bins, **kicks, **QUIET}
        )
        warpsph.run(scene, out_dir=outs[mode])
    a, b = final_arrays(outs["global"]), final_arrays(outs["individual"])
    assert a.keys() == b.keys() and len(a) >= 4  # alpha_i enters the velocities and energies
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_sedov_blast_with_a_switch_and_individual_steps(tmp_path):
    """scenes/sedov.yaml as shipped (Morris & Monaghan switch) at 12^3 with individual steps: the
    shock radius within 5 % of R_s (the 3-D verification's bound at ~1e4 particles; global steps
    give -2.7 % here, individual -2.6 %) and the energy conserved to 2e-3 (global 4e-4,
    individual 7e-4 measured), with several times fewer force evaluations than the global
    step's 39 per particle (measured 8.8): each alpha_i is advanced over its own steps."""
    scene = warpsph.load_scene(
        SCENES / "sedov.yaml", {"initial.particles": 1728, "integrator.timesteps": "individual", **QUIET}
    )
    out = tmp_path / "o"
    warpsph.run(scene, out_dir=out)
    s = load_results(out)["summary"]
    assert abs(s["sedov"]["shock_radius_relative_error"]) < 0.05, s["sedov"]
    assert abs(s["relative_energy_change"]) < 2e-3, s["relative_energy_change"]
    assert s["force_evaluations_per_particle"] < 39 / 2


@pytest.fixture(scope="module")
def collision_runs(tmp_path_factory):
    """The first 1500 s of the shipped 2 x 300 collision (bodies approaching, not yet touching):
    global and individual steps at the scene's Courant factor, individual also at half of it."""
    runs = {}
    for mode, c in (("global", 0.3), ("individual", 0.3), ("individual", 0.15)):
        out = tmp_path_factory.mktemp(f"{mode}_{c}") / "run"
        factors = {
            "integrator.courant": c,
            "integrator.force_factor": c * 0.25 / 0.3,
            "integrator.gravity_factor": c * 0.25 / 0.3,
        }
        warpsph.run(collision(**{"integrator.timesteps": mode, **factors}), out_dir=out)
        runs[mode, c] = load_results(out)
    return runs


def _drifts(results):
    rows = results["diagnostics"]
    P = np.array([[r[f"momentum_{a}"] for a in "xyz"] for r in rows])
    E = np.array([r["total_energy"] for r in rows])
    return np.abs(P[-1] - P[0]).max() / (2 * M_BODY * V_ESC), abs(E[-1] - E[0]) / abs(rows[0]["gravitational_energy"])


def test_individual_steps_use_several_bins(collision_runs):
    s = collision_runs["individual", 0.3]["summary"]
    assert s["substeps"] > s["steps"]  # blocks with more than one substep
    assert s["force_evaluations_per_particle"] < s["substeps"]  # not every particle every substep
    # gravity once per block (the default): every particle at each block's end, and at the start
    assert s["gravity_evaluations_per_particle"] == s["steps"] + 1 < s["force_evaluations_per_particle"]


def test_momentum_at_synchronisation(collision_runs):
    """The two bodies are the same relaxed planet, translated: each particle of one has a twin in
    the other with the same step limits, so the twins sit in the same bins and their kicks mirror
    each other. Individual steps do not conserve momentum in general (the next test), but here the
    two bodies' errors cancel, and total momentum stays at round-off unless the update treats
    twins differently: a kick or bin that depends on thread or particle order, a race in the wake
    requests, or state read before it is written would show far above 1e-13 (the bodies' own
    momenta are 0.3 M v_esc)."""
    for key, results in collision_runs.items():
        dP, _ = _drifts(results)
        assert dP < 1e-13, (key, dP)


def test_momentum_drift_of_unequal_bodies_shrinks_with_the_step(tmp_path):
    """With a 350-particle second body the twins of the test above are gone, and the momentum
    error of individual steps with each particle's own kicks (``hydro_kicks: particle``) shows: a
    pair (i, j) in different bins exchanges its impulse on two
    time grids (docs/timesteps.md, "What is conserved"). It is an integration error, so it must
    shrink with the step: halving the Courant and force factors must cut it by more than 1.5x
    (first order gives 2x, second 4x; measured over these 1500 s of approach, with gravity once
    per block, whose impulses cancel exactly at block ends: 1.7e-6 and 4.4e-7 M v_esc, 3.9x;
    with gravity per particle step 1.2e-6 and 4.2e-7)."""
    drift = {}
    for c in (0.3, 0.15):
        out = tmp_path / f"c{c}"
        warpsph.run(
            collision(
                **{
                    "initial.bodies": [{"particles": 300}, {"particles": 350}],
                    "integrator.timesteps": "individual",
                    "integrator.hydro_kicks": "particle",
                    "integrator.courant": c,
                    "integrator.force_factor": c * 0.25 / 0.3,
                    "integrator.gravity_factor": c * 0.25 / 0.3,
                }
            ),
            out_dir=out,
        )
        drift[c], _ = _drifts(load_results(out))
    assert drift[0.3] > 1e-12, drift  # not cancelled by a symmetry
    assert drift[0.15] < drift[0.3] / 1.5, drift


def _unequal_bodies(out, **extra):
    """The approach of the test above (a 300- and a 350-particle body, 1500 s): momentum and
    angular momentum drifts over the run in M v_esc and M R v_esc, and the energy error."""
    warpsph.run(
        collision(
            **{
                "initial.bodies": [{"particles": 300}, {"particles": 350}],
                "integrator.timesteps": "individual",
                **extra,
            }
        ),
        out_dir=out,
    )
    rows = load_results(out)["diagnostics"]
    P = np.array([[r[f"momentum_{a}"] for a in "xyz"] for r in rows])
    L = np.array([[r[f"angular_momentum_{a}"] for a in "xyz"] for r in rows])
    E = np.array([r["total_energy"] for r in rows])
    M = 2 * M_BODY
    return (
        np.abs(P - P[0]).max() / (M * V_ESC),
        np.abs(L - L[0]).max() / (M * R_BODY * V_ESC),
        np.abs(E - E[0]).max() / abs(rows[0]["gravitational_energy"]),
    )


def test_pairwise_kicks_conserve_the_momentum_of_unequal_bodies(tmp_path):
    """With pairwise kicks each pair's hydrodynamic impulse is the same for both members, paid in
    full by every block's end (kernels/pairs/pair_kicks.py), and gravity once per block gives
    every particle the same trapezoid impulse: momentum is conserved to round-off at every output
    (the bodies' momenta are 0.3 M v_esc; 1e-13 leaves a few hundred roundings of 1e-16). The own-
    force kicks drift (1.7e-6 measured, the test above). Angular momentum is not exact (what is
    owed is paid at the particle's next closing kick, where it has moved on, and gravity is held
    through the block): measured 5.3e-8 against 6.7e-7 with own-force kicks; asserted at least
    4x smaller. The energy error stays within the own-force scheme's (measured 7.3e-6 against
    2.1e-5)."""
    p_pair, l_pair, e_pair = _unequal_bodies(tmp_path / "pairwise", **{"integrator.hydro_kicks": "pairwise"})
    p_own, l_own, e_own = _unequal_bodies(tmp_path / "particle", **{"integrator.hydro_kicks": "particle"})
    assert p_pair < 1e-13 < p_own, (p_pair, p_own)
    assert l_pair < l_own / 4, (l_pair, l_own)
    assert e_pair < e_own, (e_pair, e_own)


def test_split_gravity_with_pairwise_kicks_conserves_angular_momentum(tmp_path):
    """Gravity once per block is held through the block on each particle's own kicks
    (``gravity_steps: block``): a fine particle is kicked by g of the block's start at positions
    its pressure has moved it to since, and the torques of a pair's held forces no longer cancel.
    Split (``gravity_steps: split``) gives the block's gravity as two half kicks at its ends,
    where every particle is synchronised at the positions g was evaluated at, so its torques
    cancel as the global leapfrog's do; with pairwise hydrodynamic kicks what remains is the
    order of the owed payments (pairs evaluated before what is owed is paid). Measured over the
    approach of the unequal bodies: |dL| 7.4e-9 against 5.4e-8 held (M R v_esc), asserted at least
    4x smaller; momentum stays at round-off (every impulse is a pair's); the energy error,
    1.2e-6 against 9.5e-6, must not be larger than held gravity's."""
    p_split, l_split, e_split = _unequal_bodies(
        tmp_path / "split", **{"integrator.hydro_kicks": "pairwise", "integrator.gravity_steps": "split"}
    )
    _, l_held, e_held = _unequal_bodies(
        tmp_path / "held", **{"integrator.hydro_kicks": "pairwise", "integrator.gravity_steps": "block"}
    )
    assert p_split < 1e-13, p_split
    assert l_split < l_held / 4, (l_split, l_held)
    assert e_split < e_held, (e_split, e_held)


def test_pairwise_kicks_conserve_momentum_in_a_3d_shock_tube(tmp_path):
    """Without gravity every impulse is a pair's: Sod's tube in the periodic box (jittered
    lattices, 5625 particles) with individual steps, to t = 0.02, where the finest bin holds the
    particles at the discontinuity and the rest sit one or two bins coarser. Total momentum starts
    at 0; with pairwise kicks it stays at round-off (measured 1e-16 of sum |m v|), with the
    own-force kicks it does not (measured 5e-6)."""
    totals = {}
    for kicks in ("particle", "pairwise"):
        out = tmp_path / kicks
        scene = warpsph.load_scene(
            SCENES / "sod_3d.yaml",
            {
                "initial.particles": 5625,
                "initial.cross_section": 0.2,
                "time.t_end": 0.02,
                "time.output_interval": 0.02,
                "output.vtk": False,
                "integrator.timesteps": "individual",
                "integrator.hydro_kicks": kicks,
            },
        )
        warpsph.run(scene, out_dir=out)
        f = load_results(out)["final"]
        m, v = f["masses"], f["velocities"]
        totals[kicks] = np.abs((m[:, None] * v).sum(axis=0)).max() / (m * np.linalg.norm(v, axis=1)).sum()
        assert load_results(out)["summary"]["substeps"] > load_results(out)["summary"]["steps"]
    assert totals["pairwise"] < 1e-13 < totals["particle"], totals


def test_energy_error_against_the_global_run(collision_runs):
    """Second order: halving the Courant and force factors cuts the energy error by about 4
    (at least 2.5 asserted, first order would give 2); at the scene's factors the individual
    steps' error stays within the same order as the global run's (measured 5x, with gravity once per block and with
    particle gravity; bound 20x)."""
    _, e_global = _drifts(collision_runs["global", 0.3])
    _, e_coarse = _drifts(collision_runs["individual", 0.3])
    _, e_fine = _drifts(collision_runs["individual", 0.15])
    assert e_fine < e_coarse / 2.5, (e_coarse, e_fine)
    assert e_coarse < 20 * e_global, (e_coarse, e_global)
    assert e_coarse < 1e-4


@pytest.mark.parametrize("kicks, gravity_steps", [("particle", "block"), ("pairwise", "block"), ("pairwise", "split")])
def test_resume_is_bitwise_identical(kicks, gravity_steps, tmp_path):
    """Stopped between outputs (after a checkpoint, which is taken at a block end where every
    particle is synchronised) and resumed: the snapshots and diagnostics are the uninterrupted
    run's, so the bins and the inactive particles' last evaluations came back from the checkpoint
    (with pairwise kicks, the block's first pair pass is made from the synchronised state that
    a checkpoint holds; split gravity's opening kick is made from the block's start gravity that
    it holds)."""
    scene = collision(
        **{
            "integrator.timesteps": "individual",
            "integrator.hydro_kicks": kicks,
            "integrator.gravity_steps": gravity_steps,
            "checkpoints.interval": 200.0,
        }
    )
    ref = tmp_path / "ref"
    warpsph.run(scene, out_dir=ref)
    out = tmp_path / "run"
    with pytest.raises(Interrupted):
        warpsph.run(scene, out_dir=out, should_stop=stop_at(13))
    warpsph.resume(out)
    assert (out / "diagnostics.csv").read_bytes() == (ref / "diagnostics.csv").read_bytes()
    paths = sorted((ref / "snapshots").glob("*.hdf5"))
    assert len(paths) == 3
    for path in paths:
        a, b = read_snapshot(path), read_snapshot(out / "snapshots" / path.name)
        for name, values in a.items():
            if isinstance(values, np.ndarray):
                assert np.array_equal(values, b[name]), (path.name, name)


@pytest.mark.parametrize(
    "override, words",
    [
        ("integrator.method=rk4", "need method leapfrog"),
        ("integrator.dt=10.0", "remove integrator.dt"),
        ("integrator.time_bins=1", "integrator.time_bins"),
        ("integrator.timesteps=global --set integrator.limiter=false", "acts on individual time steps only"),
        (
            "integrator.timesteps=global --set integrator.gravity_steps=particle",
            "gravity_steps acts on individual time steps",
        ),
        (
            "integrator.timesteps=global --set integrator.gravity_steps=split",
            "gravity_steps acts on individual time steps",
        ),
        (
            "integrator.timesteps=global --set integrator.hydro_kicks=pairwise",
            "hydro_kicks acts on individual time steps",
        ),
        (
            "integrator.hydro_kicks=pairwise --set integrator.gravity_steps=particle",
            "pairwise kicks take gravity once per block",
        ),
        ("integrator.gravity_steps=split", "split gravity goes with integrator.hydro_kicks: pairwise"),
    ],
)
def test_scenes_individual_steps_cannot_run_are_refused(override, words, tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "warpsph",
            str(SCENES / "planet.yaml"),
            "--quiet",
            "--out",
            str(tmp_path / "o"),
            "--set",
            "integrator.timesteps=individual",
            *sum((["--set", o] for o in override.split(" --set ")), []),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_limiter_wakes_the_cold_neighbours_of_a_blast():
    """A planet at rest whose central particles get a 30x hotter energy (a blast): their limits
    drop by about 5x, so without the limiter they would sit 2-3 bins below the cold gas around
    them (measured by their own limits alone). After every substep, for every particle active at
    it and each neighbour j (r < support max(h_i, h_j)), i never sits more than 2 bins coarser
    than j (Saitoh & Makino 2009), and an inactive j is updated within 4 of i's new steps (woken,
    its step cut short, where it would wait longer: Durier & Dalla Vecchia 2012). Some cold particle must have been
    woken (its step cut short) for the test to mean anything."""
    from scipy.spatial import cKDTree

    from warpsph.kernels.pairs.limiter import LIMITER_BINS
    from warpsph.run import Simulation

    sim = Simulation(planet(**{"integrator.timesteps": "individual"}))
    st, integ = sim.state, sim.integrator
    Y = st.Y.numpy()
    r = np.linalg.norm(Y[:, :3] - np.average(Y[:, :3], axis=0, weights=st.mass.numpy()), axis=1)
    hot = r < np.quantile(r, 0.05)
    Y[hot, 6] *= 30.0
    st.Y.assign(Y)
    integ.start()
    support = sim.model.scheme.support
    seen = {"substeps": 0, "woken": 0}
    replay = integ.graphs.run

    def checked(name, launches):
        ends_before = integ.tick_end.numpy().copy()
        replay(name, launches)
        if name != "substep":
            return
        seen["substeps"] += 1
        active = st.active.numpy() > 0
        t, ends = int(integ.ticks.numpy()[1]), integ.tick_end.numpy()
        if t == 1 << integ.bins:
            return  # the block's end: every particle is synchronised, new bins come with the next block
        k = integ.time_bin.numpy()
        seen["woken"] += int(np.sum(~active & (ends < ends_before)))
        x, h = integ.Y_pred.numpy()[:, :3], st.smoothing_length.numpy()
        tree = cKDTree(x)
        for i in np.flatnonzero(active):
            for j in tree.query_ball_point(x[i], support * h.max()):
                if j == i or np.linalg.norm(x[i] - x[j]) >= support * max(h[i], h[j]):
                    continue
                assert k[j] - k[i] <= LIMITER_BINS, (i, j, k[i], k[j])
                if not active[j]:
                    # j is updated within 2^LIMITER_BINS of i's new steps
                    assert ends[j] - t <= (1 << LIMITER_BINS) * (1 << (integ.bins - k[i])), (
                        i,
                        j,
                        k[i],
                        k[j],
                        t,
                        ends[j],
                    )

    integ.graphs.run = checked
    for _ in range(3):
        integ.step(integ.dt_next)
    assert seen["substeps"] > 3 and seen["woken"] > 0, seen


@pytest.mark.parametrize("kicks", ["particle", "pairwise"])
def test_momentum_through_wake_ups(kicks):
    """The hot-centre planet of the test above, 3 blocks, in which cold particles are woken. With
    pairwise kicks a woken particle keeps its shared hydrodynamic opening kick and corrects only
    its held gravity (timebins.reopen), so every pair's impulses stay equal and opposite: total
    momentum at each block's end stays at round-off (1e-13 of sum |m v| leaves room for a few
    hundred roundings of 1e-16; measured 5e-17, with 267 steps cut short). The own-force kicks,
    with their single-particle wake-up correction and mixed-bin pairs, do not (measured 2-3e-5:
    more than 1e-11 asserted, so that the set-up is not one whose symmetry hides the error)."""
    from warpsph.run import Simulation

    sim = Simulation(planet(**{"integrator.timesteps": "individual", "integrator.hydro_kicks": kicks}))
    st, integ = sim.state, sim.integrator
    Y = st.Y.numpy()
    r = np.linalg.norm(Y[:, :3] - np.average(Y[:, :3], axis=0, weights=st.mass.numpy()), axis=1)
    Y[r < np.quantile(r, 0.05), 6] *= 30.0
    st.Y.assign(Y)
    integ.start()
    m = st.mass.numpy()
    P0 = (m[:, None] * st.Y.numpy()[:, 3:6]).sum(axis=0)
    woken = [0]
    replay = integ.graphs.run

    def counted(name, launches):  # inactive particles whose step a substep cut short
        ends_before, replay_result = integ.tick_end.numpy().copy(), replay(name, launches)
        if name == "substep":
            woken[0] += int(np.sum((st.active.numpy() == 0) & (integ.tick_end.numpy() < ends_before)))
        return replay_result

    integ.graphs.run = counted
    drift = []
    for _ in range(3):
        integ.step(integ.dt_next)
        v = st.Y.numpy()[:, 3:6]
        drift.append(np.abs((m[:, None] * v).sum(axis=0) - P0).max() / (m * np.linalg.norm(v, axis=1)).sum())
    assert woken[0] > 0, woken
    if kicks == "pairwise":
        assert max(drift) < 1e-13, drift
    else:
        assert max(drift) > 1e-11, drift


def test_a_bin_count_that_cannot_reach_t_end_is_refused(tmp_path):
    """Blocks are at most 2^(time_bins - 2) times the smallest limit at t = 0 (about 12 s for the
    lab planet): with 2 bins, 20 000 s need more than 5 blocks even at 100x that limit."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "warpsph",
            str(SCENES / "planet.yaml"),
            "--quiet",
            "--out",
            str(tmp_path / "o"),
            "--set",
            "integrator.timesteps=individual",
            "--set",
            "integrator.time_bins=2",
            "--set",
            "integrator.max_steps=5",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2, proc.stderr
    assert "integrator.time_bins: 2 bins" in proc.stderr and "integrator.max_steps 5" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "o" / "snapshots").exists()


def test_sedov_blast_needs_the_limiter(tmp_path):
    """A 12^3 Sedov blast (scenes/sedov.yaml, switch off): the ambient gas, at 1e-6 of the blast's
    pressure, has step limits thousands of times longer than the hot centre, so without the
    limiter it sits in coarse bins and is hit by the shock between its evaluations. With the
    limiter the energy error stays at the global leapfrog's level (global 4e-4, measured 9e-4;
    asserted 2e-3); without, it is 8x larger (7e-3; asserted > 4x). At 8000 particles the gap
    is 1.3e-3 against 0.19 (docs/timesteps.md)."""
    errors = {}
    for limiter in (True, False):
        scene = warpsph.load_scene(
            SCENES / "sedov.yaml",
            {
                "initial.particles": 1728,
                "hydro.viscosity.switch": "none",
                "integrator.timesteps": "individual",
                "integrator.limiter": limiter,
            },
        )
        out = tmp_path / f"limiter_{limiter}"
        warpsph.run(scene, out_dir=out)
        errors[limiter] = abs(load_results(out)["summary"]["relative_energy_change"])
    assert errors[True] < 2e-3, errors
    assert errors[False] > 4 * errors[True], errors


def test_the_high_resolution_scene_runs_at_a_small_particle_count(tmp_path):
    """scenes/collision_hires.yaml as shipped but for the particle count (2 x 400) and the end
    (1000 s, before contact): it runs with individual steps and tree gravity, writes snapshots
    without VTK frames, and keeps the energy of two approaching bodies to the level of the
    individual-step collision runs above (2.3e-5 at 2 x 300 over 1500 s with direct gravity;
    2.3e-5 measured here; asserted 1e-4, leaving room for the tree's force error of ~1e-5)."""
    scene = warpsph.load_scene(
        SCENES / "collision_hires.yaml",
        {
            "initial.bodies": [{"particles": 400}, {"particles": 400}],
            "time.t_end": 1000.0,
            "time.output_interval": 500.0,
            "render.movie": False,
            "render.stills": False,
        },
    )
    assert scene["integrator"]["timesteps"] == "individual" and scene["gravity"]["method"] == "tree"
    out = tmp_path / "o"
    warpsph.run(scene, out_dir=out)
    res = load_results(out)
    assert res["summary"]["integrator"] == "leapfrog-individual"
    assert len(res["snapshots"]) == 3 and not (out / "frames.pvd").exists()
    assert res["summary"]["energy_error_over_grav"] < 1e-4


def _hot_centre_blocks(monkeypatch, capacity, blocks=3):
    """The hot-centre planet of the wake-up tests, ``blocks`` blocks with the limiter's pair list
    of capacity ``capacity`` (0: the limiter queries the grid): the final Y, and after each
    substep the time bins, the wake-up requests and the pair counts of the active particles."""
    import warpsph.config.scheme as scheme_module
    from warpsph.run import Simulation

    monkeypatch.setattr(scheme_module, "PAIR_LIST_CAPACITY", capacity)
    sim = Simulation(planet(**{"integrator.timesteps": "individual"}))
    st, integ = sim.state, sim.integrator
    assert sim.model.scheme.pair_list == capacity
    Y = st.Y.numpy()
    r = np.linalg.norm(Y[:, :3] - np.average(Y[:, :3], axis=0, weights=st.mass.numpy()), axis=1)
    Y[r < np.quantile(r, 0.05), 6] *= 30.0
    st.Y.assign(Y)
    integ.start()
    seen = {"bins": [], "wake": [], "counts": []}
    replay = integ.graphs.run

    def recorded(name, launches):
        replay(name, launches)
        if name == "substep":
            active = st.active.numpy() > 0
            seen["bins"].append(integ.time_bin.numpy().copy())
            seen["wake"].append(integ.wake.numpy().copy())
            if capacity:
                seen["counts"].append(sim.model.fields.pair_count.numpy()[active])

    integ.graphs.run = recorded
    for _ in range(blocks):
        integ.step(integ.dt_next)
    return st.Y.numpy(), seen


def test_the_limiters_pair_list_changes_no_bit(monkeypatch):
    """The limiter walking the force pass's pair list (kernels/pairs/pair_list.py) gives the grid
    sweep's results bit for bit: Y, every substep's time bins and wake-up requests, on the
    hot-centre planet whose cold particles are woken; with the capacity as shipped (the list
    used) and with capacity 4 (every particle's pairs overflow: the grid fallback)."""
    from warpsph.config.scheme import PAIR_LIST_CAPACITY

    Y_grid, grid = _hot_centre_blocks(monkeypatch, 0)
    assert len(grid["bins"]) > 3 and any(np.any(w >= 0) for w in grid["wake"])
    for capacity in (PAIR_LIST_CAPACITY, 4):
        Y, listed = _hot_centre_blocks(monkeypatch, capacity)
        counts = np.concatenate(listed["counts"])
        if capacity == 4:
            assert np.all(counts > capacity), counts.min()
        else:
            assert np.all(counts <= capacity) and counts.min() > 0, (counts.min(), counts.max())
        assert np.array_equal(Y, Y_grid)
        assert len(listed["bins"]) == len(grid["bins"])
        for a, b in zip(listed["bins"], grid["bins"]):
            assert np.array_equal(a, b)
        for a, b in zip(listed["wake"], grid["wake"]):
            assert np.array_equal(a, b)
