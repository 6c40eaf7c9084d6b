"""Benchmark (not a test): self-gravity, direct sum and tree, and the wall time of collisions.

    python benchmarks/bench_gravity.py [--device cpu] [--sizes 1000,4000] [--collisions 300,1500]
                                       [--skip-collisions] [--repeat 5]
    python benchmarks/bench_gravity.py --tree [--tree-sizes 10000,100000] [--thetas 0.3,0.5,0.7,1.0]
    python benchmarks/bench_gravity.py --break-even [--break-even-sizes 300,600,1000,2000,5000]
    python benchmarks/bench_gravity.py --step [--step-particles 50000] [--steps 2] [--step-gravity tree]
                                       [--step-threads 2,1]
                                       [--step-set hydro.smoothing.fast=true]

1. Pair interactions per second of the direct-sum gravity kernel (kernels/gravity.py), adaptive
   softening correction on (as in planet runs), float32 and float64: N particles of a planet-like
   clump, the kernel launched ``repeat`` times after a warm-up, N (N - 1) pairs per launch.
2. Wall time of scenes/collision.yaml (to its t_end, or --t-end) with 2 x N particles, written
   to a temporary folder, by phase: set-up (relaxing the planet, once for both bodies, into a
   temporary cache unless --cache-dir names one that already holds it), stepping, output.
3. ``--tree``: the tree (kernels/tree.py) against the direct sum on the same planet-like clump
   (float64, adaptive softening with its correction): median and 99th-percentile relative force
   error and seconds per evaluation (tree build, zeta pass, walk) for each opening angle. The
   reference is the direct sum for a random sample of --sample particles (all of them up to
   that size; the particles are shuffled, so the first ones are a random sample); the direct
   time above --sample particles is that launch scaled by N / sample.
4. ``--break-even``: seconds per gravity evaluation, direct against tree at the defaults, for
   the ``method: auto`` switch (warpsph.terms.self_gravity.TREE_ABOVE).
5. ``--step``: one full step (hydro + gravity, leapfrog, the captured step graph) of
   scenes/collision.yaml with 2 x --step-particles particles, unrelaxed
   (initial.relax.dynamical_times = 0), gravity method --step-gravity (default tree), timed
   over --steps steps after two (compile, capture), then the force evaluation split into hydro
   and gravity (launched directly), and the mean Newton iterations for h of the last timed
   step; once per host thread count in --step-threads, on the same model side by side
   (parallel.py), with the speed-up over the first.

Prints one table per part. Timings depend on the machine; the numbers quoted in reports name it.
Warp runs a CPU kernel on one thread; the pair loops are split over WARPSPH_THREADS host
threads (default: every core, parallel.py) from parallel.SPLIT_ABOVE particles on.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def pair_rate(n: int, precision: str, device: str, repeat: int) -> tuple[float, float]:
    import warp as wp

    from warpsph.config.params import Params
    from warpsph.config.scene import Scene, resolve
    from warpsph.initial.polytrope import build_polytrope, place_particles
    from warpsph.model.force_model import ForceModel
    from warpsph.model.state import InitialParticles, ParticleState

    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    x = place_particles(poly, n, 0)
    m = np.full(n, 1.0 / n)
    h = 1.2 * (m / np.maximum(poly.density(np.linalg.norm(x, axis=1)), 0.01)) ** (1 / 3)
    raw = {
        "scene": {"precision": precision, "device": device},
        "units": {"system": "SI"},
        "initial": {"kind": "planets", "bodies": [{}]},
        "hydro": {"smoothing": {"mode": "adaptive"}},
        "gravity": {"method": "direct"},
        "time": {"t_end": 1.0, "output_interval": 1.0},
    }
    scene = Scene(resolve(raw))
    init = InitialParticles(x, np.zeros_like(x), m, np.ones(n), h, np.arange(n))
    state = ParticleState(init, 3, precision, device)
    model = ForceModel(Params.from_scene(scene), state, internal={"G": 1.0})
    model.rhs(state.Y, state.F)  # density, h, Omega; compiles everything
    grav = model.gravity
    grav.accumulate(state.F)
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    for _ in range(repeat):
        grav.accumulate(state.F)
    wp.synchronize_device(device)
    seconds = (time.perf_counter() - t0) / repeat
    return n * (n - 1) / seconds, seconds


def collision_time(n: int, device: str, cache_dir: str, t_end: float | None) -> dict:
    from warpsph.config.scene import load_scene
    from warpsph.run import run

    overrides = {
        "initial.bodies": [{"particles": n}, {"particles": n}],
        "initial.relax.cache_dir": cache_dir,
        "scene.device": device,
    }
    if t_end is not None:
        overrides.update({"time.t_end": t_end, "time.output_interval": min(500.0, t_end)})
    scene = load_scene(ROOT / "scenes" / "collision.yaml", overrides)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        result = run(scene, out_dir=Path(out) / "run")
        total = time.perf_counter() - t0
    s = result.summary
    d = result.diagnostics
    Eg = abs(d[0]["gravitational_energy"])
    dE = max(abs(r["total_energy"] - d[0]["total_energy"]) for r in d) / Eg
    return {"total": total, **s["wall_time_s"], "steps": s["steps"], "dE": dE, "t_end": scene["time"]["t_end"]}


def _planet_clump(n: int, seed: int = 0):
    from warpsph.initial.polytrope import build_polytrope, place_particles

    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    x = place_particles(poly, n, seed)
    x = x[np.random.default_rng(seed + 1).permutation(n)]  # the first K are a random sample
    m = np.full(n, 1.0 / n)
    h = 1.2 * (m / np.maximum(poly.density(np.linalg.norm(x, axis=1)), 0.01)) ** (1 / 3)
    return x, m, h


def _gravity_model(x, m, h, device: str, precision: str = "float64", **gravity):
    from warpsph.config.params import Params
    from warpsph.config.scene import Scene, resolve
    from warpsph.model.force_model import ForceModel
    from warpsph.model.state import InitialParticles, ParticleState

    raw = {
        "scene": {"precision": precision, "device": device},
        "units": {"system": "SI"},
        "initial": {"kind": "planets", "bodies": [{}]},
        "hydro": {"smoothing": {"mode": "adaptive", "tolerance": 1e-6}},
        "gravity": gravity,
        "time": {"t_end": 1.0, "output_interval": 1.0},
    }
    n = len(m)
    init = InitialParticles(x, np.zeros_like(x), m, np.ones(n), h, np.arange(n))
    state = ParticleState(init, 3, precision, device)
    scene = Scene(resolve(raw))
    params = Params.from_scene(scene)
    model = ForceModel(params, state, internal={"G": 1.0})
    return model, state, params.gravity


def _seconds(fn, device: str, repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls (after one warm-up call)."""
    import warp as wp

    fn()
    wp.synchronize_device(device)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        wp.synchronize_device(device)
        best = min(best, time.perf_counter() - t0)
    return best


def tree_table(sizes, thetas, sample: int, device: str, repeat: int) -> None:
    import warp as wp

    from warpsph.kernels import gravity as gk
    from warpsph.terms.self_gravity import SelfGravity

    print("tree against direct sum (float64, planet-like clump, adaptive softening + correction; leaf 8, group 16)")
    print(
        "zeta (the correction's neighbour sum) comes from the density pass in a simulation and is not timed here; "
        "the direct row includes its hash-grid pass"
    )
    print("| N | method | theta | median rel. error | 99 % | s / evaluation | build | walk |")
    print("|---|---|---|---|---|---|---|---|")
    for n in sizes:
        x, m, h = _planet_clump(n)
        model, state, gravity_config = _gravity_model(x, m, h, device, method="direct")
        direct = model.gravity
        model.use_terms([t for t in model.terms if t is not direct])
        model.rhs(state.Y, state.F)  # density, h, Omega of the clump (hydro alone)
        model.use_terms([*model.terms, direct])
        k = min(n, sample)
        F = wp.zeros_like(state.F)

        def zeta():
            wp.launch(
                gk.gravity_zeta,
                dim=n,
                inputs=[0, 1, n, model.grid.id, state.points, state.mass, state.smoothing_length, state.density],
                outputs=[direct.zeta],
                device=device,
            )

        def reference():
            F.zero_()
            wp.launch(
                gk.direct_gravity_kernel(True, state.scalar),
                dim=k,
                inputs=[
                    0,
                    1,
                    k,
                    state.points,
                    state.mass,
                    state.smoothing_length,
                    state.omega,
                    direct.zeta,
                    direct.G,
                    direct.softening,
                    n,
                    state.active,
                ],
                outputs=[F, direct.potential],
                device=device,
            )

        # the direct method's evaluation: the zeta pass (hash grid) for all N, the sum for k of them
        t_direct = (
            _seconds(zeta, device, 1 if n > 20000 else repeat)
            + _seconds(reference, device, 1 if n > 20000 else repeat) * n / k
        )
        a_ref = F.numpy()[:k, 3:6].astype(np.float64)
        note = "" if k == n else f" (est. from {k})"
        print(f"| {n} | direct | – | 0 | 0 | {t_direct:.3g}{note} | | |", flush=True)
        for theta in thetas:
            grav = SelfGravity(
                1.0, state, model.grid, True, replace(gravity_config, method="tree", opening_angle=theta)
            )
            tree = grav.tree
            F.zero_()
            grav.accumulate(F)
            wp.synchronize_device(device)
            a = F.numpy()[:k, 3:6].astype(np.float64)
            err = np.linalg.norm(a - a_ref, axis=1) / np.linalg.norm(a_ref, axis=1)
            r = 2 if n > 20000 else repeat
            t_build = _seconds(lambda: tree.build(state.points, state.mass, state.smoothing_length), device, r)
            t_walk = _seconds(lambda: tree.gravity(grav.G, state.active, F, grav.potential), device, r)
            total = t_build + t_walk
            print(
                f"| {n} | tree | {theta:g} | {np.median(err):.2e} | {np.percentile(err, 99):.2e} | {total:.3g} | "
                f"{t_build:.3g} | {t_walk:.3g} |",
                flush=True,
            )


def break_even(sizes, device: str, repeat: int) -> None:
    from warpsph.terms.self_gravity import TREE_ABOVE, SelfGravity

    print(f"direct against tree, seconds per gravity evaluation (float64, defaults; auto switches at {TREE_ABOVE})")
    print("| N | direct s | tree s | direct / tree |")
    print("|---|---|---|---|")
    for n in sizes:
        x, m, h = _planet_clump(n)
        model, state, gravity_config = _gravity_model(x, m, h, device, method="direct")
        model.rhs(state.Y, state.F)
        t = {}
        for method in ("direct", "tree"):
            grav = SelfGravity(1.0, state, model.grid, True, replace(gravity_config, method=method))
            t[method] = _seconds(lambda: grav.accumulate(state.F), device, repeat)
        print(f"| {n} | {t['direct']:.3g} | {t['tree']:.3g} | {t['direct'] / t['tree']:.2f} |", flush=True)


def collision_step(n: int, steps: int, device: str, method: str, threads_list, settings=()) -> None:
    import warp as wp

    import warpsph
    from warpsph.config.scene import load_scene, parse_override
    from warpsph.integrate.integrators import StepGraphs

    overrides = {
        "initial.bodies": [{"particles": n}, {"particles": n}],
        "initial.relax.dynamical_times": 0,
        "initial.relax.cache": False,
        "scene.device": device,
        "gravity.method": method,
    }
    overrides.update(dict(parse_override(text) for text in settings))
    os.environ["WARPSPH_THREADS"] = str(max(threads_list))
    scene = load_scene(ROOT / "scenes" / "collision.yaml", overrides)
    t0 = time.perf_counter()
    sim = warpsph.Simulation(scene)
    integ = sim.integrator
    integ.start()
    wp.synchronize_device(device)
    setup = time.perf_counter() - t0
    model, st = sim.model, sim.state
    grav = model.gravity
    extra = "".join(f"; --set {text}" for text in settings)
    print(
        f"scenes/collision.yaml, 2 x {n} particles, unrelaxed, float64, leapfrog; gravity method {grav.method}, "
        f"theta {grav.opening_angle:g}{extra}; set-up {setup:.1f} s"
    )
    print(
        "| particles | threads | s / step | force evaluation s | hydro s | gravity s | h iterations | step speed-up |"
    )
    print("|---|---|---|---|---|---|---|---|")
    first = None
    for threads in threads_list:
        model.launcher.use_threads(threads)
        integ.graphs = StepGraphs(model.launcher, lambda: model.grid.version)
        integ.step(integ.dt_next)  # launched directly (loads the modules the first time)
        integ.step(integ.dt_next)  # captures the step
        wp.synchronize_device(device)
        t0 = time.perf_counter()
        for _ in range(steps):
            integ.step(integ.dt_next)
        wp.synchronize_device(device)
        per_step = (time.perf_counter() - t0) / steps
        iterations = float(np.mean(model.fields.iterations.numpy())) if model.scheme.adaptive_h else 0.0
        t_rhs = _seconds(lambda: model.rhs(st.Y, st.F), device, 1)
        t_grav = _seconds(lambda: grav.accumulate(st.F), device, 1)
        first = first or per_step
        print(
            f"| {2 * n} | {model.launcher.parts} | {per_step:.3g} | {t_rhs:.3g} | {t_rhs - t_grav:.3g} "
            f"| {t_grav:.3g} | {iterations:.2f} | {first / per_step:.2f} |",
            flush=True,
        )


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="cpu")
    p.add_argument("--sizes", default="1000,4000")
    p.add_argument("--collisions", default="300,1500", help="particles per planet")
    p.add_argument("--skip-collisions", action="store_true")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--cache-dir", default=None, help="relaxed-planet cache (default: a temporary folder)")
    p.add_argument("--t-end", type=float, default=None, help="collision end time [s] (default: the scene's)")
    p.add_argument("--tree", action="store_true", help="part 3 only: tree error and time against direct")
    p.add_argument("--tree-sizes", default="10000,100000")
    p.add_argument("--thetas", default="0.3,0.5,0.7,1.0")
    p.add_argument("--sample", type=int, default=2000, help="particles with a direct reference (part 3)")
    p.add_argument("--break-even", action="store_true", help="part 4 only: direct against tree by N")
    p.add_argument("--break-even-sizes", default="300,600,1000,2000,5000")
    p.add_argument("--step", action="store_true", help="part 5 only: one step of a large collision")
    p.add_argument("--step-particles", type=int, default=50000, help="particles per planet (part 5)")
    p.add_argument("--steps", type=int, default=2, help="timed steps (part 5)")
    p.add_argument(
        "--step-gravity", default="tree", choices=("direct", "tree", "auto"), help="gravity.method for part 5"
    )
    p.add_argument("--step-threads", default="2,1", help="host thread counts timed side by side (part 5)")
    p.add_argument(
        "--step-set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="scene override for part 5 (repeatable)",
    )
    args = p.parse_args()
    os.environ.setdefault("WARP_CACHE_PATH", str(ROOT / ".warp_cache"))
    import warp as wp

    wp.config.quiet = True
    wp.init()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; device {args.device}; "
        f"warp {wp.__version__}"
    )
    print()
    if args.tree or args.break_even or args.step:
        if args.tree:
            tree_table(
                [int(v) for v in args.tree_sizes.split(",")],
                [float(v) for v in args.thetas.split(",")],
                args.sample,
                args.device,
                args.repeat,
            )
            print()
        if args.break_even:
            break_even([int(v) for v in args.break_even_sizes.split(",")], args.device, args.repeat)
            print()
        if args.step:
            collision_step(
                args.step_particles,
                args.steps,
                args.device,
                args.step_gravity,
                [int(v) for v in args.step_threads.split(",")],
                args.step_set,
            )
        return 0
    print("gravity direct sum (adaptive-softening correction on)")
    print(f"{'N':>7} {'precision':>9} {'s/launch':>10} {'pairs/s':>10}")
    for n in (int(v) for v in args.sizes.split(",")):
        for precision in ("float32", "float64"):
            rate, seconds = pair_rate(n, precision, args.device, args.repeat)
            print(f"{n:7d} {precision:>9} {seconds:10.4f} {rate:10.3e}")
    if args.skip_collisions:
        return 0
    print()
    print("scenes/collision.yaml (float64), 2 x N particles; set-up includes relaxing the planet (5 t_dyn)")
    print(
        f"{'N/planet':>8} {'t_end s':>8} {'total s':>8} {'setup s':>8} {'step s':>8} {'out s':>6} {'steps':>6} "
        f"{'max|dE|/|Eg|':>12}"
    )
    with tempfile.TemporaryDirectory() as tmp_cache:
        cache = args.cache_dir or tmp_cache
        for n in (int(v) for v in args.collisions.split(",")):
            r = collision_time(n, args.device, cache, args.t_end)
            print(
                f"{n:8d} {r['t_end']:8.0f} {r['total']:8.1f} {r['startup']:8.1f} {r['stepping']:8.1f} "
                f"{r['output']:6.1f} {r['steps']:6d} {r['dE']:12.2e}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
