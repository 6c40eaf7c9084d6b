"""The CUDA build check (tests/cuda_build.py) on tiny modules: a kernel that does not build for
CUDA fails it with the kernel's name, wherever the error is (its own code, a function it calls,
a function called through another one, a generic kernel's overloads), kernels beside it are not
blamed, and the cubin cache is keyed by the module's content. The real modules are built by the
check's own step in .ci/run, not here."""

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import warp as wp

ROOT = Path(__file__).resolve().parents[1]
CHECK = ROOT / "tests" / "cuda_build.py"

wp.init()
pytestmark = pytest.mark.skipif(not wp._src.context.runtime.is_cuda_enabled, reason="warp-lang here has no NVRTC")

#: a native function that compiles for the CPU and not for CUDA
HOST_ONLY = '''
import warp as wp
from typing import Any

HOST_ONLY = """
#if defined(__CUDA_ARCH__)
    {{error}};
#endif
    return x;
"""

@wp.func_native(HOST_ONLY.format(error="not_declared_for_cuda"))
def host_only(x: float) -> float: ...

@wp.func_native(HOST_ONLY.format(error="also_not_declared_for_cuda"))
def host_only_too(x: float) -> float: ...

@wp.func
def through_a_function(x: float):
    return host_only_too(x) + 1.0
'''

BROKEN = (
    HOST_ONLY
    + """
@wp.kernel
def calls_it(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = host_only(a[i])

@wp.kernel
def calls_it_through_a_function(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = through_a_function(a[i])

@wp.kernel
def innocent_bystander(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = a[i] + 1.0

@wp.kernel(module="unique")
def generic_caller(a: wp.array(dtype=Any)):
    i = wp.tid()
    a[i] = a[i] + type(a[i])(host_only(float(a[i])))

wp.overload(generic_caller, [wp.array(dtype=wp.float32)])
wp.overload(generic_caller, [wp.array(dtype=wp.float64)])

@wp.kernel(module="unique")
def builds(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = a[i] * {factor}
"""
)


def run_check(module_file: Path, cache: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    args = [sys.executable, str(CHECK), "--modules-from", str(module_file), "--cache", str(cache), "--jobs", "2"]
    return subprocess.run(args, check=False, capture_output=True, text=True, env=env, timeout=300)


def module_lines(stdout: str) -> dict[str, str]:
    """module name -> what the check did with it (compiled, cached, FAILED)."""
    out = {}
    for line in stdout.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[1] == "s":
            out[parts[3]] = parts[2]
    return out


def test_a_kernel_that_does_not_build_for_cuda_fails_the_check_with_its_name(tmp_path):
    source = tmp_path / "kernels_under_test.py"
    source.write_text(textwrap.dedent(BROKEN.format(factor="2.0")))
    result = run_check(source, tmp_path / "cache")
    assert result.returncode == 1, result.stdout + result.stderr
    done = module_lines(result.stdout)
    assert done["kernels_under_test"] == "FAILED"
    generic = [name for name in done if name.startswith("generic_caller_")]
    builds = [name for name in done if name.startswith("builds_")]
    assert [done[n] for n in generic] == ["FAILED"] and [done[n] for n in builds] == ["compiled"]
    blamed = [line for line in result.stderr.splitlines() if line.startswith("does not build for CUDA: ")]
    text = "\n".join(blamed)
    # the file's own module: both broken kernels, each with the function where NVRTC stopped
    both = "(sm_80, sm_90)"
    assert f"kernels_under_test {both}: function host_only_0 (in kernel calls_it): " in text
    assert f"kernels_under_test {both}: function host_only_too_0 (in kernel calls_it_through_a_function): " in text
    # the generic kernel's module, named once for both overloads
    assert sum(f"{generic[0]} {both}: function host_only_0 (in kernel generic_caller)" in line for line in blamed) == 1
    assert "innocent_bystander" not in text and not any(b in text for b in builds)
    assert result.stderr.splitlines()[-1] == f"2 of 3 modules do not build for CUDA: {generic[0]}, kernels_under_test"
    # nothing of a failed build is left in the cache, nor a cubin that a later run would take as built
    cache = tmp_path / "cache"
    assert not [p for p in cache.rglob("*") if re.search(r"_p\d+_t\d+$", p.name)]
    assert [p.parent.name.split("-")[0] for p in cache.rglob("*.cubin")] == [builds[0]] * 2


def test_the_cache_is_keyed_by_the_modules_content(tmp_path):
    source = tmp_path / "fine.py"
    fine = """
import warp as wp

@wp.kernel
def scale(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = a[i] * {factor}
"""
    cache = tmp_path / "cache"
    states = []
    for factor in ("2.0", "2.0", "3.0"):
        source.write_text(textwrap.dedent(fine.format(factor=factor)))
        result = run_check(source, cache)
        assert result.returncode == 0, result.stdout + result.stderr
        states.append(module_lines(result.stdout)["fine"])
    # built, kept, a changed kernel built again (beside the first one's cubins)
    assert states == ["compiled", "cached", "compiled"]
    cubins = sorted(p.name.split(".")[-2] for p in cache.rglob("*.cubin"))
    assert cubins == ["sm80", "sm80", "sm90", "sm90"]


@pytest.mark.parametrize(
    "args, named",
    [(["--arch", "12"], "--arch"), (["--modules-from", "no_such_file.py"], "--modules-from")],
)
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, args, named):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    args = [sys.executable, str(CHECK), *args, "--cache", str(tmp_path)]
    result = subprocess.run(args, check=False, capture_output=True, text=True, env=env)
    assert result.returncode == 2
    lines = [line for line in result.stderr.splitlines() if not line.startswith("Warp CUDA warning")]
    assert len(lines) == 1 and lines[0].startswith(named) and not list(tmp_path.iterdir())


RUN_AND_LIST = """
import json, sys
import warp as wp
import warpsph
scene = warpsph.load_scene(sys.argv[1], {"time.t_end": 0.02, "time.output_interval": 0.01})
warpsph.run(scene)
print(json.dumps(sorted(n for n, m in wp._src.context.user_modules.items() if m.execs)))
"""

FOUND = """
import json, sys
sys.path.insert(0, "tests")
import cuda_build
found = cuda_build.scene_modules([cuda_build.Path(sys.argv[1])], variants=False)
print(json.dumps(sorted(c.module.name for c in found)))
"""


@pytest.mark.parametrize("scene", ["sod.yaml", "sod_best.yaml"])
def test_the_check_covers_every_module_a_run_of_the_scene_loads(scene):
    """A short run on the CPU (set-up, steps, outputs, the L1 errors) loads no module that the
    check's set-up of the scene (as shipped, no variants) did not find."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    path = str(ROOT / "scenes" / scene)
    lists = []
    for code in (RUN_AND_LIST, FOUND):
        args = [sys.executable, "-c", code, path]
        out = subprocess.run(args, check=True, capture_output=True, text=True, env=env, cwd=ROOT)
        lists.append(set(json.loads(out.stdout.splitlines()[-1])))
    loaded, found = lists
    assert loaded and loaded <= found, sorted(loaded - found)
    assert any(name.startswith("pair_pass__hydro_forces") for name in loaded)  # the generated force kernel


def test_the_scenes_and_study_points_it_builds_are_enumerated():
    """Every shipped scene, its variants and every point of every shipped study load as the check
    sets them up (planets without a relaxation): the enumeration itself, without the builds."""
    sys.path.insert(0, str(ROOT / "tests"))
    import cuda_build

    paths = sorted((ROOT / "scenes").glob("*.yaml")) + sorted((ROOT / "scenes" / "studies").glob("*.yaml"))
    labels = [label for label, scene in cuda_build.scene_variants(paths) if scene is not None]
    for path in paths:
        assert any(label.startswith(path.name) or f"/{path.name} " in label for label in labels), path.name
    assert any("[fixed softening, tree]" in label for label in labels)
