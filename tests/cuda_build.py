"""Every Warp module a shipped scene needs builds for CUDA (sm_80 and sm_90), checked without a GPU.

    python tests/cuda_build.py [--arch 80 90] [--cache DIR] [--jobs N] [--step] [SCENE_OR_STUDY.yaml ...]
    python tests/cuda_build.py --modules-from FILE.py      (the Warp modules of one Python file)

Warp compiles CUDA ahead of time with the NVRTC bundled in warp-lang (``wp.compile_aot_module``):
no GPU or driver is needed, so this is what proves on a CPU-only machine that the kernels build
for CUDA. The modules checked are

* the kernel files of warpsph and render (each file is one Warp module, both precisions), and
* the pair kernels generated for each scene's scheme (kernels/pairs: one module per kernel),
  found the way a run makes them: every ``scenes/*.yaml`` (or the scenes given) is set up on the
  CPU at its own particle counts, to its first force evaluation (``--step``: and one step);
  planets are relaxed for zero dynamical times (the relaxation's force model is still built and
  evaluated) and not cached. Particle counts are kept because the scheme depends on them
  (2-D/3-D adaptive h: h-level grids from 500 particles on). Each scene is also set up with
  ``scene.precision=float32`` and, if it steps with leapfrog, with
  ``integrator.timesteps=individual`` and with ``hydro_kicks=pairwise`` (the switches
  docs/accuracy.md and docs/timesteps.md document); and each point of every study file in
  ``scenes/studies/`` as the study runs it (kernel, viscosity and conductivity options);
* and any other module that one of those set-ups loaded.

Compiled cubins are kept in ``--cache`` (default ``${XDG_CACHE_HOME:-~/.cache}/warpsph/cuda-aot``),
one folder per module named by the Warp version, the NVRTC version and Warp's content hash of the
module (the code of its kernels and functions and its build options); the file in it names the
arch. A cubin is only there if that exact build succeeded, so a module found there is not built
again and a changed module always is. Failures are never cached.

Warp's module registry (``warp._src.context.user_modules``) is what tells which modules exist;
a module's hash and file names are Warp's own (``get_module_hash``, ``get_module_identifier``).

Prints one line per module (time, what was done, name); a module that fails names its kernels
(and the function where NVRTC's error is) on stderr. Exit status: 0 all built, 1 some module does
not build for CUDA, 2 bad arguments or a scene that cannot be set up.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import re
import shutil
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import warp as wp  # noqa: E402  (after the repository is on sys.path)

ARCHS = (80, 90)
PACKAGES = ("warpsph", "render")
#: documented switches that change a scene's generated kernels: (label, overrides, leapfrog only):
#: individual time steps (docs/timesteps.md) and single precision (docs/accuracy.md)
VARIANTS = (
    ("", {}, False),
    (" [individual]", {"integrator.timesteps": "individual"}, True),
    (" [individual, pairwise]", {"integrator.timesteps": "individual", "integrator.hydro_kicks": "pairwise"}, True),
    (" [float32]", {"scene.precision": "float32"}, False),
)
#: options whose kernels no shipped scene uses, built on one scene each (scene file -> variants):
#: a fixed gravitational softening makes its own direct-sum and tree modules (and a density
#: kernel without the zeta sum)
OPTION_VARIANTS = {
    "planet.yaml": (
        (" [fixed softening]", {"gravity.softening": 1.0e6}, False),
        (" [fixed softening, tree]", {"gravity.softening": 1.0e6, "gravity.method": "tree"}, False),
    ),
}
#: planets: a relaxation of zero length builds and evaluates the same force model; nothing cached
NO_RELAXATION = {"initial.relax.dynamical_times": 0.0, "initial.relax.cache": False}


def default_cache() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "warpsph" / "cuda-aot"


@dataclass
class Checked:
    """One module to build: where it came from and, after the build, what happened per arch."""

    module: object  # warp Module
    origin: str  # "kernel file" or the first scene whose set-up made or loaded it
    seconds: float = 0.0
    done: dict = field(default_factory=dict)  # arch -> "compiled" | "cached"
    errors: dict = field(default_factory=dict)  # arch -> exception text


# --------------------------------------------------------------------------- which modules


def kernel_files() -> list[str]:
    """Dotted names of the files of warpsph and render that define Warp kernels."""
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if "@wp.kernel" in path.read_text(encoding="utf-8"):
                names.append(".".join(path.relative_to(ROOT).with_suffix("").parts))
    return names


def has_kernels(module) -> bool:
    return any(not k.is_generic or k.overloads for k in module.kernels.values())


def project_module(module) -> bool:
    """Whether a Warp module's kernels are warpsph's or render's (kernel files and generated)."""
    return any(getattr(k.func, "__module__", "").split(".")[0] in PACKAGES for k in module.kernels.values())


def loaded(module) -> bool:
    return bool(module.execs)


def registered() -> dict:
    return dict(wp._src.context.user_modules)


def is_study(path: Path) -> bool:
    """A study file names its scene file (``scene: ../sod.yaml``); a scene's ``scene`` is a section."""
    from warpsph.config.yaml_safe import load_file

    raw = load_file(path)
    return isinstance(raw, dict) and isinstance(raw.get("scene"), str)


def study_points(path: Path):
    """(label, scene) for each point of a study file, as the study runs it."""
    import warpsph
    from warpsph.config.params import Params
    from warpsph.studies.study import load_study

    study = load_study(path)
    extra = NO_RELAXATION if Params.from_scene(study.scene).initial.has_bodies else {}
    for point in study.points:
        scene = warpsph.load_scene(study.scene_path, {**point.overrides, **extra})
        yield f"{path.parent.name}/{path.name} {point.label}", scene


def scene_variants(paths: list[Path], variants: bool = True):
    """(label, scene) for each scene and (``variants``) each of its documented variants that the
    scene accepts; for a study file, each of its points."""
    import warpsph
    from warpsph.errors import SceneError

    for path in paths:
        if is_study(path):
            yield from study_points(path)
            continue
        base = warpsph.load_scene(path)
        extra = NO_RELAXATION if base["initial"]["kind"] == "planets" else {}
        chosen = VARIANTS + OPTION_VARIANTS.get(path.name, ()) if variants else VARIANTS[:1]
        for suffix, switches, leapfrog_only in chosen:
            if leapfrog_only and base["integrator"]["method"] != "leapfrog":
                continue  # individual time steps are leapfrog's
            if switches and all(base[k.split(".")[0]][k.split(".")[1]] == v for k, v in switches.items()):
                continue  # the scene as shipped
            try:
                scene = base.with_overrides({**extra, **switches}) if extra or switches else base
            except SceneError as exc:
                print(f"  {path.name}{suffix}: not a valid variant ({exc}); skipped", flush=True)
                continue
            yield f"{path.name}{suffix}", scene


def set_up(scene, step: bool) -> None:
    """Set ``scene`` up on the CPU as a run does, to its first force evaluation and time step
    (``integrator.start``), and with ``step`` take one step. The set-up makes every generated
    kernel (the force model's and the time bins' constructors call the factories); a step only
    loads more of the kernel files' modules, which are all checked anyway."""
    import warpsph

    sim = warpsph.Simulation(scene, device="cpu")
    sim.integrator.start()
    if step:
        sim.integrator.step(sim.integrator.dt_next)
    wp.synchronize()


def scene_modules(paths: list[Path], step: bool = False, variants: bool = True) -> list[Checked]:
    """The kernel files' modules and those the scenes' set-ups make or load."""
    for name in kernel_files():
        importlib.import_module(name)
    from warpsph.errors import NumericalError, SceneError

    found = {name: Checked(m, "kernel file") for name, m in registered().items() if project_module(m)}
    start_all = time.perf_counter()
    for label, scene in scene_variants(paths, variants):
        start = time.perf_counter()
        try:
            set_up(scene, step)
        except (SceneError, NumericalError) as exc:
            raise SceneError(f"{label}: cannot be set up: {exc}") from None
        new = [n for n, m in registered().items() if n not in found and (project_module(m) or loaded(m))]
        for n in new:
            found[n] = Checked(wp._src.context.user_modules[n], label)
        print(f"  set up {label}: {time.perf_counter() - start:.1f} s, {len(new)} new module(s)", flush=True)
    print(f"scenes set up in {time.perf_counter() - start_all:.1f} s", flush=True)
    return [c for c in found.values() if has_kernels(c.module)]


def file_modules(path: Path) -> list[Checked]:
    """The Warp modules defined by one Python file (its own and its ``module="unique"`` kernels).
    A file of warpsph or render is imported by its dotted name (its relative imports resolve),
    and only the modules of its own kernels are taken, not those of what it imports."""
    before = set(registered())
    resolved = path.resolve()
    inside = resolved.is_relative_to(ROOT) and resolved.relative_to(ROOT).parts[0] in PACKAGES
    if inside:
        name = ".".join(resolved.relative_to(ROOT).with_suffix("").parts)
        importlib.import_module(name)
    else:
        name = path.stem
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    ours = [m for n, m in registered().items() if n not in before or n == name]
    if inside:
        ours = [m for m in ours if any(getattr(k.func, "__module__", "") == name for k in m.kernels.values())]
    return [Checked(m, path.name) for m in ours if has_kernels(m)]


# --------------------------------------------------------------------------- building


def cache_folder(cache: Path, module) -> Path:
    """The module's folder in the cache: Warp and NVRTC versions, module name, content hash."""
    toolkit = wp._src.context.runtime.toolkit_version
    nvrtc = "nvrtc-" + ".".join(map(str, toolkit)) if toolkit else "nvrtc-none"
    return cache / f"warp-{wp.__version__}-{nvrtc}" / f"{module.name}-{module.get_module_hash().hex()}"


def build(checked: Checked, cache: Path, archs: tuple) -> None:
    """Build one module for every arch (a cubin already in its cache folder is kept)."""
    folder = cache_folder(cache, checked.module)
    start = time.perf_counter()
    for arch in archs:
        before = set(os.listdir(folder)) if folder.is_dir() else set()
        try:
            (artifact,) = wp.compile_aot_module(checked.module, arch=[arch], module_dir=folder)
            checked.done[arch] = "cached" if artifact.name in before else "compiled"
        except Exception as exc:  # noqa: BLE001 - a module that does not build is the check's finding
            checked.errors[arch] = f"{type(exc).__name__}: {exc}"
    checked.seconds = time.perf_counter() - start


@contextmanager
def native_stderr(log: Path):
    """Send the process's stderr (file descriptor 2: NVRTC's error log) to ``log`` meanwhile."""
    sys.stderr.flush()
    saved = os.dup(2)
    with open(log, "wb") as sink:
        os.dup2(sink.fileno(), 2)
    try:
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)


# --------------------------------------------------------------------------- naming what failed

#: the spurious error of CPython 3.11's AST constructor under threads (check, below)
AST_RACE = "SystemError: AST constructor recursion depth mismatch"
ERROR_AT = re.compile(r'^"?(wp_[\w.]+?)\.cu"?\((\d+)\): (?:error|catastrophic error): (.*)$')
INSTANTIATED_AT = re.compile(r'at line (\d+) of "?(?:[^"\s]*/)?(wp_[\w.]+?)\.cu"?')
DEFINITION = re.compile(r'^(?:extern "C" __global__ void|static CUDA_CALLABLE [^(]*?)\s*\b(\w+)\($')


def definitions(source: str) -> list[tuple[int, int, str]]:
    """(first line, last line, name) of each top-level function of a generated .cu file."""
    out, lines = [], source.splitlines()
    for i, line in enumerate(lines, start=1):
        m = DEFINITION.match(line)
        if m:
            end = next((j for j in range(i, len(lines) + 1) if lines[j - 1] == "}"), len(lines))
            out.append((i, end, m.group(1)))
    return out


def kernel_names(module) -> dict[str, str]:
    """Generated name of each kernel overload (``<key>_<hash>``) -> the kernel's Python name."""
    names = {}
    for key, kernel in module.kernels.items():
        for k in kernel.overloads.values() if kernel.is_generic else (kernel,):
            if k.hash is not None:
                names[k.get_mangled_name()] = key
    return names


def kernels_reaching(function: str, defs: list, lines: list[str], kernels: dict[str, str]) -> list[str]:
    """The kernels whose code calls ``function``, directly or through other functions."""
    body = {name: "\n".join(lines[a - 1 : b]) for a, b, name in defs}
    seen, todo, found = {function}, [function], set()
    while todo:
        callee = re.compile(rf"\b{re.escape(todo.pop())}\(")
        for name, text in body.items():
            if name not in seen and callee.search(text.split("\n", 1)[-1]):
                seen.add(name)
                todo.append(name)
                base = re.sub(r"_cuda_kernel_(forward|backward)$", "", name)
                if base in kernels:
                    found.add(kernels[base])
    return sorted(found)


def where(module, source: Path | None, line: int) -> str:
    """'kernel K' or 'function F (in kernels K, L)' for a line of the module's generated source."""
    kernels = kernel_names(module)
    if source is None or not source.is_file():
        return "kernels " + ", ".join(sorted(set(kernels.values())) or module.kernels)
    lines = source.read_text(encoding="utf-8", errors="replace").splitlines()
    defs = definitions("\n".join(lines))
    inside = [d for d in defs if d[0] <= line <= d[1]]
    if not inside:
        return "kernels " + ", ".join(sorted(set(kernels.values())))
    name = inside[-1][2]
    base = re.sub(r"_cuda_kernel_(forward|backward)$", "", name)
    if base in kernels:
        return f"kernel {kernels[base]}"
    users = kernels_reaching(name, defs, lines, kernels)
    return f"function {name}" + (f" (in kernel {', '.join(users)})" if users else "")


def failure_lines(checked: Checked, cache: Path, log_text: str) -> list[str]:
    """One line per NVRTC error of this module (or its exception), naming module and kernel."""
    module = checked.module
    stem = module.get_module_identifier()
    folder = cache_folder(cache, module)
    # the build folders Warp leaves when a build of this process fails
    leftovers = sorted(folder.parent.glob(f"{folder.name}_p{os.getpid()}_t*"))
    source = next((p / f"{stem}.cu" for p in leftovers if (p / f"{stem}.cu").is_file()), None)
    archs = ", ".join(f"sm_{a}" for a in sorted(checked.errors))
    out = []
    for text in log_text.splitlines():
        m = ERROR_AT.match(text.strip())
        if m and m.group(1) == stem:
            at = where(module, source, int(m.group(2)))
            out.append(f"{module.name} ({archs}): {at}: {m.group(3)} ({stem}.cu:{m.group(2)})")
            continue
        m = INSTANTIATED_AT.search(text)
        if m and m.group(2) == stem and out:
            out[-1] += f", from {where(module, source, int(m.group(1)))}"
    if not out:  # codegen errors (Python) name the kernel and line themselves
        for arch, error in checked.errors.items():
            first = error.strip().splitlines()[0] if error.strip() else error
            out.append(f"{module.name} (sm_{arch}): {first}; kernels {', '.join(module.kernels)}")
    for p in leftovers:
        shutil.rmtree(p, ignore_errors=True)  # this check's own failed build folders
    return sorted(set(out), key=out.index)


# --------------------------------------------------------------------------- the check


def check(modules: list[Checked], cache: Path, archs: tuple, jobs: int) -> int:
    """Build every module; print one line per module; name every failure. Returns the exit code."""
    print(
        f"building {len(modules)} Warp modules for {', '.join(f'sm_{a}' for a in archs)} "
        f"(NVRTC {wp._src.context.runtime.toolkit_version}, warp {wp.__version__}); cache {cache}",
        flush=True,
    )
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "nvrtc.log"
        with native_stderr(log), ThreadPoolExecutor(max(1, jobs)) as pool:
            for c in pool.map(lambda c: (build(c, cache, archs), c)[1], sorted(modules, key=lambda c: c.module.name)):
                state = "FAILED" if c.errors else ("cached" if set(c.done.values()) == {"cached"} else "compiled")
                n = len(c.module.kernels)
                kernels = f"{n} kernel{'s' * (n != 1)}"
                print(f"{c.seconds:7.1f} s  {state:8s}  {c.module.name}  ({kernels}; {c.origin})", flush=True)
            # CPython 3.11's AST constructor can raise a spurious SystemError when threads parse
            # at once (python/cpython gh-106905): Warp's code generation parses
            # kernel source, so a module that failed so is built again alone, on this thread
            for c in modules:
                if any(AST_RACE in text for text in c.errors.values()):
                    print(f"{c.module.name}: {AST_RACE} (CPython gh-106905): built again alone", flush=True)
                    c.errors.clear()
                    build(c, cache, archs)
        log_text = log.read_text(encoding="utf-8", errors="replace")
    failed = sorted((c for c in modules if c.errors), key=lambda c: c.module.name)
    if log_text.strip():  # NVRTC's log and any warning printed while building, after the module lines
        sys.stderr.write(log_text if log_text.endswith("\n") else log_text + "\n")
    wall = time.perf_counter() - start
    if not failed:
        print(f"all {len(modules)} modules build for CUDA ({wall:.1f} s)", flush=True)
        return 0
    for c in failed:
        for line in failure_lines(c, cache, log_text):
            print(f"does not build for CUDA: {line}", file=sys.stderr)
    names = ", ".join(c.module.name for c in failed)
    print(f"{len(failed)} of {len(modules)} modules do not build for CUDA: {names}", file=sys.stderr)
    return 1


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    every = "scenes/*.yaml, scenes/studies/*.yaml"
    p.add_argument("scenes", nargs="*", type=Path, help=f"scene or study files (default: {every})")
    p.add_argument("--modules-from", type=Path, help="check the Warp modules defined by this Python file instead")
    p.add_argument("--arch", type=int, nargs="+", default=list(ARCHS), help="CUDA compute capabilities (default 80 90)")
    p.add_argument("--cache", type=Path, default=default_cache(), help="cubin cache folder (default %(default)s)")
    jobs = os.cpu_count() or 1
    p.add_argument("--jobs", type=int, default=jobs, help="modules built at once (default: one per core)")
    p.add_argument("--step", action="store_true", help="take one step after each scene's set-up (slower; same modules)")
    return p.parse_args(argv)


def main(argv: list[str]) -> int:
    args = parse(argv)
    wp.config.log_level = wp.LOG_ERROR
    wp.init()
    runtime = wp._src.context.runtime
    if not runtime.is_cuda_enabled:
        print("warp-lang here was built without CUDA (no NVRTC): nothing can be checked", file=sys.stderr)
        return 2
    unsupported = [a for a in args.arch if a not in runtime.nvrtc_supported_archs]
    if unsupported:
        supported = sorted(runtime.nvrtc_supported_archs)
        print(f"--arch: NVRTC here cannot build {unsupported}; it builds {supported}", file=sys.stderr)
        return 2
    if args.modules_from is not None:
        if not args.modules_from.is_file():
            print(f"--modules-from: {args.modules_from} is not a file", file=sys.stderr)
            return 2
        modules = file_modules(args.modules_from)
    else:
        from warpsph.errors import SceneError

        shipped = sorted((ROOT / "scenes").glob("*.yaml")) + sorted((ROOT / "scenes" / "studies").glob("*.yaml"))
        paths = args.scenes or shipped
        try:
            modules = scene_modules(paths, args.step)
        except SceneError as exc:
            print(f"{exc}", file=sys.stderr)
            return 2
    if not modules:
        print("no Warp module with kernels found", file=sys.stderr)
        return 2
    return check(modules, args.cache, tuple(args.arch), args.jobs)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
