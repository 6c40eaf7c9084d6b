"""Property-based fuzzing of the shipped scenes: mutate their types, ranges and structure (and
their text) and require that validation answers with a SceneError (exit 2) or accepts, quickly,
never with any other exception; a few mutated scenes run end to end in a subprocess, which must
exit 0, 2 or 3 within a time bound and print no traceback."""

import os
import subprocess
import sys
import time

import pytest

hypothesis = pytest.importorskip("hypothesis")
from conftest import ROOT, SCENES  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from warpsph.config import preflight  # noqa: E402
from warpsph.config.params import Params  # noqa: E402
from warpsph.config.scene import resolve  # noqa: E402
from warpsph.config.yaml_safe import dumps, load_file, loads  # noqa: E402
from warpsph.errors import SceneError  # noqa: E402
from warpsph.initial import build_initial  # noqa: E402

SHIPPED = sorted(SCENES.glob("*.yaml"))
RAW = {path.name: load_file(path) for path in SHIPPED}

#: A small, fast base for the end-to-end runs (mutations land on top of it).
SMALL_SOD = {**RAW["sod.yaml"], "time": {"t_end": 0.004, "output_interval": 0.002}}
SMALL_SOD["initial"] = {**SMALL_SOD["initial"], "particles": 80}
SMALL_SOD["hydro"] = {**SMALL_SOD["hydro"], "smoothing": {"mode": "constant", "length": 0.04}}

#: Values that probe types and ranges: huge and tiny numbers, non-finite ones, wrong types,
#: control characters, deep and wide containers.
HOSTILE = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, -1, 1, 2, 10**12, 10**29, 10**400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e-300, -1e-300, 1e300, 1e308, 5e-324, 4.999, 5.0, 1.0, 0.5]),
    st.text(max_size=20),
    st.sampled_from(["adaptive", "1e-300", "1e400", "banana", "a\x00b", "\x1b[2J", "1280x720", "0x0", "", "cuda:9"]),
    st.booleans(),
    st.none(),
    st.lists(st.floats(allow_nan=False, width=32), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)


def leaf_paths(node, prefix=()):
    """Every path into a raw scene (sections, keys and list items)."""
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from leaf_paths(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from leaf_paths(value, prefix + (i,))


def mutate(raw, path, action, value):
    """A copy of ``raw`` with the node at ``path`` replaced, deleted, given an unknown key, or
    wrapped in a list."""
    import copy

    raw = copy.deepcopy(raw)
    if not path:
        return value if action == "replace" else [raw]
    parent = raw
    for part in path[:-1]:
        parent = parent[part]
    last = path[-1]
    if action == "replace":
        parent[last] = value
    elif action == "delete":
        del parent[last]
    elif action == "wrap":
        parent[last] = [parent[last]]
    elif action == "unknown" and isinstance(parent[last], dict):
        parent[last]["not_a_key"] = value
    return raw


@st.composite
def mutated_scene(draw, names=tuple(RAW)):
    name = draw(st.sampled_from(names))
    raw = SMALL_SOD if name == "sod_small" else RAW[name]
    for _ in range(draw(st.integers(1, 3))):
        paths = list(leaf_paths(raw))
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "wrap", "unknown"]))
        raw = mutate(raw, path, action, draw(HOSTILE))
    return name, raw


def validate(raw):
    """What the command line does before a run: resolve, pre-flight, and for tubes the set-up."""
    data = resolve(raw)
    params = Params.from_scene(data)
    preflight.check_scene(params, None)
    if params.initial.kind == "riemann_tube" and preflight.particle_count(params)[0] <= 100_000:
        build_initial(params)
    return data


FAST = settings(max_examples=400, deadline=2000, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


@FAST
@given(mutated_scene())
def test_mutated_scenes_validate_or_refuse(case):
    _, raw = case
    start = time.perf_counter()
    try:
        data = validate(raw)
    except SceneError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 400, str(exc)
    else:
        assert resolve(loads(dumps(data), "round trip")) == data  # what a run writes reads back
    assert time.perf_counter() - start < 2.0


@FAST
@given(
    st.sampled_from(SHIPPED),
    st.lists(
        st.tuples(
            st.integers(0, 4000),
            st.sampled_from(
                ["&a ", "*a", "\x00", ":", "- ", "{", "]", "\n", "  ", "'", "9" * 50, "<<: ", "!!python/object "]
            ),
        ),
        min_size=1,
        max_size=4,
    ),
)
def test_mutated_scene_text_loads_or_refuses(path, edits):
    text = path.read_text()
    for position, insert in edits:
        k = position % (len(text) + 1)
        text = text[:k] + insert + text[k:]
    try:
        raw = loads(text, str(path))
        if not isinstance(raw, dict):
            return
        validate(raw)
    except SceneError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 400, str(exc)


def _quick(raw) -> bool:
    """Only scenes that (if valid) finish in seconds run end to end."""
    try:
        data = resolve(raw)
    except SceneError:
        return True  # refused at load: quick
    except Exception:  # noqa: BLE001 - the subprocess must show it, not this filter
        return True
    params = Params.from_scene(data)
    n, _ = preflight.particle_count(params)
    return params.initial.kind == "riemann_tube" and n <= 400 and preflight.output_count(params) <= 20


@settings(max_examples=5, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(case=mutated_scene(names=("sod_small",)))
def test_mutated_scenes_run_end_to_end(case, tmp_path_factory):
    _, raw = case
    hypothesis.assume(_quick(raw))
    folder = tmp_path_factory.mktemp("fuzz")
    scene = folder / "scene.yaml"
    scene.write_text(dumps(raw, sort_keys=False))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "warpsph", str(scene), "--out", str(folder / "out"), "--quiet"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode in (0, 2, 3), proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr, proc.stderr
