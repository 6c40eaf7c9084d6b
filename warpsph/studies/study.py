"""Speed-accuracy studies: one scene run at many settings, each point in its own process.

    python -m warpsph study STUDY.yaml [--out DIR] [--workers N] [--scheduler ADDRESS] [--overwrite] [--list]

A study file (YAML; ready-made ones in scenes/studies/):

    name: lab_tube                 # default: the file name without .yaml
    description: free text
    scene: ../sod.yaml             # the scene, relative to the study file (required)
    base:                          # overrides for every point; default: no VTK frames, no snapshots,
      output.vtk: false            # no wall-clock checkpoints
    params:                        # study variables (numbers) for `derived`; swept as params.NAME
      h_factor: 1.0
    sweep:                         # a full grid: the product of the lists (first key outermost);
      initial.particles: [400, 1600]   # or a list of such grids, whose union is taken
      integrator.method: [leapfrog, rk45]
    points:                        # explicit points, after the grid (mappings of overrides)
      - {integrator.method: rk4, integrator.dt: 0.001}
    derived:                       # per point, in order, unless the point sets the key itself
      hydro.smoothing.length: "0.01 * 400 / initial.particles * params.h_factor"
    metric: l1_density             # accuracy on the Pareto plot (see study_report.METRICS)
    cost: total                    # wall time on the Pareto plot: total | stepping | startup_stepping
    series: initial.particles      # points that differ only in this key are joined in the plot
    workers: 2                     # points at once (default: the machine's cores; each point then
                                   # gets cores / workers threads unless WARPSPH_THREADS is set)
    timeout_s: 3600                # per point: a point over it is stopped and recorded as timeout
    out: out/studies/lab_tube      # relative to the current folder (default out/studies/NAME)

Derived values are arithmetic over dotted keys and params (warpsph.studies.arith: + - * / ** and a few
functions; nothing is eval-ed). A key's value for a point is, in order: what the point sets, a
derived rule, ``base``, the scene file, the scene default.

Every point is validated as a scene before anything runs: a bad study gives one line naming the
file and key, exit 2, and nothing is written. Each point then runs as its own
``python -m warpsph SCENE --out DIR/points/NNN --set ...`` process, one dask.distributed task per
point (warpsph/studies/dask_points.py: a LocalCluster, or the cluster of ``--scheduler``), so points run in
parallel and a point that fails (a numerical failure, exit 3; a refused fixed dt, exit 2; a timeout) is recorded
with its message while the study goes on. Outputs in the study folder (see study_report):
points.csv, table.md, pareto.png, study.yaml (the expanded points), points/NNN/ (each point's
summary.json, diagnostics.csv, scene.yaml, point.json, stderr.txt). An existing, non-empty study
folder is refused unless --overwrite, which removes only the study's own files from a folder that a
study marked (warpsph/io/run_folder.py).
"""

from __future__ import annotations

import copy
import difflib
import itertools
import json
import math
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from warpsph.argparsing import OneLineParser
from warpsph.config.preflight import check_study_size
from warpsph.config.yaml_safe import dumps, load_file
from warpsph.errors import OutputError, SceneError
from warpsph.io.atomic import atomic_write_text
from warpsph.studies import arith

STUDY_KEYS = {
    "name": "short name (default: the file name)",
    "description": "free text",
    "scene": "scene file, relative to the study file (required)",
    "base": "overrides applied to every point",
    "params": "study variables (numbers) usable in derived rules as params.NAME",
    "sweep": "full grid {dotted key: [values]} or a list of grids",
    "points": "explicit points: a list of {dotted key: value}",
    "derived": "{dotted key: expression} evaluated per point",
    "metric": "accuracy figure for the Pareto plot",
    "cost": "wall-time figure for the Pareto plot: total, stepping or startup_stepping",
    "series": "key along which the plot joins points",
    "workers": "points run at once (default: the machine's cores)",
    "timeout_s": "seconds a point may run before it is stopped",
    "out": "study folder, relative to the current folder",
}
COSTS = ("total", "stepping", "startup_stepping")
# points write no frames, no snapshots and no wall-clock checkpoints unless the study's base asks
DEFAULT_BASE = {"output.vtk": False, "output.snapshots": False, "checkpoints.wall_interval": None}


@dataclass
class Point:
    """One setting of the study: what it sets (``independent``), what follows from it
    (``derived``), and the full override mapping passed to the run."""

    index: int
    independent: dict
    derived: dict
    overrides: dict
    params: dict

    @property
    def label(self) -> str:
        if not self.independent:
            return "(scene as is)"
        return " ".join(f"{_short(k)}={_text(v)}" for k, v in self.independent.items())


@dataclass
class Study:
    path: Path
    name: str
    description: str
    scene_path: Path
    scene: Any  # the base Scene
    base: dict
    params: dict
    derived: dict
    points: list
    metric: str
    cost: str
    series: str | None
    workers: int
    timeout_s: float
    out: Path
    swept_keys: list = field(default_factory=list)


def _short(key: str) -> str:
    return key.split(".")[-1]


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def _yaml_value(value) -> str:
    """A value as one line of YAML for --set (parsed back by scene.parse_override)."""
    text = dumps(value, default_flow_style=True, width=1 << 20).strip()
    if text.endswith("\n..."):
        text = text[: -len("\n...")].strip()
    if text.endswith("..."):
        text = text[:-3].strip()
    return text


# --------------------------------------------------------------------------- loading


def load_study(path, out: str | None = None, workers: int | None = None) -> Study:
    """Read, validate and expand a study file. Raises SceneError (one line naming file and key)."""
    from warpsph.config.scene import load_scene

    path = Path(path)
    where = str(path)

    def fail(key, message):
        raise SceneError(f"{where}: {key}: {message}" if key else f"{where}: {message}")

    raw = load_file(path, "study file")
    if not isinstance(raw, dict):
        fail(None, "expected a mapping (scene, sweep, points, ...) at the top level")
    for key in raw:
        if key not in STUDY_KEYS:
            near = difflib.get_close_matches(str(key), STUDY_KEYS, n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            fail(key, f"unknown key{hint}; allowed: {', '.join(STUDY_KEYS)}")
    if "scene" not in raw:
        fail("scene", "missing required key (the scene file, relative to the study file)")
    if not isinstance(raw["scene"], str):
        fail("scene", f"expected a file name, got {raw['scene']!r}")
    scene_path = (path.parent / raw["scene"]).resolve()
    try:
        scene = load_scene(scene_path)
    except SceneError as exc:
        fail("scene", str(exc))

    name = raw.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        fail("name", f"expected a short name without '/', got {name!r}")
    description = raw.get("description", "")
    if not isinstance(description, str):
        fail("description", f"expected text, got {description!r}")

    def mapping(key, value, what):
        if value is None:
            return {}
        if not isinstance(value, dict):
            fail(key, f"expected a mapping of {what}, got {value!r}")
        for k in value:
            if not isinstance(k, str) or not k or any(not part for part in k.split(".")):
                fail(key, f"expected dotted keys (section.key), got {k!r}")
        return dict(value)

    params = mapping("params", raw.get("params"), "names to numbers")
    for k, v in params.items():
        if "." in k or isinstance(v, bool) or not isinstance(v, (int, float)):
            fail(f"params.{k}", f"expected a plain name with a number, got {v!r}")
    base = {**DEFAULT_BASE, **mapping("base", raw.get("base"), "dotted keys to values")}
    for k in base:
        if k.startswith("params."):
            fail(f"base.{k}", "set study parameters under params:, not base:")
    derived = mapping("derived", raw.get("derived"), "dotted keys to expressions")
    for k, expr in derived.items():
        if k.startswith("params."):
            fail(f"derived.{k}", "derived rules set scene keys, not params")
        if isinstance(expr, bool) or not isinstance(expr, (str, int, float)):
            fail(f"derived.{k}", f"expected an expression, got {expr!r}")
        if isinstance(expr, str):
            try:
                refs = arith.names(expr)
            except arith.ExpressionError as exc:
                fail(f"derived.{k}", str(exc))
            for ref in refs:
                if ref.startswith("params.") and ref[len("params.") :] not in params:
                    fail(f"derived.{k}", f"'{ref}' is not declared under params (have: {', '.join(params) or 'none'})")

    def check_param_keys(where_key, keys):
        for k in keys:
            if k.startswith("params.") and k[len("params.") :] not in params:
                fail(where_key, f"'{k}' is not declared under params (have: {', '.join(params) or 'none'})")

    # the grid(s)
    sweep = raw.get("sweep")
    grids = []
    if sweep is not None:
        items = sweep if isinstance(sweep, list) else [sweep]
        for g, grid in enumerate(items):
            key = "sweep" if not isinstance(sweep, list) else f"sweep[{g}]"
            grid = mapping(key, grid, "dotted keys to lists of values")
            if not grid:
                fail(key, "empty grid")
            for k, values in grid.items():
                if not isinstance(values, list) or not values:
                    fail(f"{key}.{k}", f"expected a non-empty list of values, got {values!r}")
            check_param_keys(key, grid)
            grids.append(grid)
    explicit = raw.get("points")
    check_study_size(
        "sweep",
        sum(math.prod(len(v) for v in grid.values()) for grid in grids)
        + (len(explicit) if isinstance(explicit, list) else 0),
    )
    point_maps = []
    for grid in grids:
        keys = list(grid)
        for combo in itertools.product(*(grid[k] for k in keys)):
            point_maps.append(("sweep", dict(zip(keys, combo))))
    if explicit is not None:
        if not isinstance(explicit, list):
            fail("points", f"expected a list of override mappings, got {explicit!r}")
        for k, p in enumerate(explicit):
            p = mapping(f"points[{k}]", p, "dotted keys to values")
            check_param_keys(f"points[{k}]", p)
            point_maps.append((f"points[{k}]", p))
    if not point_maps:
        point_maps.append(("scene", {}))  # no sweep, no points: the scene as it is

    metric = raw.get("metric")
    from warpsph.config.params import Params
    from warpsph.studies.report import METRICS, default_metric

    if metric is None:
        metric = default_metric(Params.from_scene(scene))
    if metric not in METRICS:
        fail("metric", f"expected one of {', '.join(METRICS)}, got {metric!r}")
    cost = raw.get("cost", "total")
    if cost not in COSTS:
        fail("cost", f"expected one of {', '.join(COSTS)}, got {cost!r}")
    series = raw.get("series")
    swept = []
    for _, p in point_maps:
        for k in p:
            if k not in swept:
                swept.append(k)
    if series is None:
        series = next((k for k in swept if k == "initial.particles"), swept[0] if swept else None)
    elif series not in swept:
        fail("series", f"'{series}' is not a key the study varies (have: {', '.join(swept) or 'none'})")
    workers_value = workers if workers is not None else raw.get("workers", os.cpu_count() or 1)
    if isinstance(workers_value, bool) or not isinstance(workers_value, int) or workers_value < 1:
        fail("workers", f"expected a whole number >= 1, got {workers_value!r}")
    timeout = raw.get("timeout_s", 3600.0)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        fail("timeout_s", f"expected a number of seconds > 0, got {timeout!r}")
    out_value = out if out is not None else raw.get("out", str(Path("out") / "studies" / name))
    if not isinstance(out_value, str) or not out_value.strip():
        fail("out", f"expected a folder name, got {out_value!r}")

    # expand and validate every point as a scene
    points, seen = [], set()
    for origin, p in point_maps:
        independent = dict(p)
        point_params = {**params, **{k[len("params.") :]: v for k, v in p.items() if k.startswith("params.")}}
        for k, v in point_params.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                fail(f"{origin}.params.{k}", f"expected a number, got {v!r}")
        scene_overrides = {**base, **{k: v for k, v in p.items() if not k.startswith("params.")}}
        derived_values = {}
        for k, expr in derived.items():
            if k in p:
                continue  # the point sets it explicitly
            if isinstance(expr, str):
                lookup = _lookup(scene, scene_overrides, derived_values, point_params)
                try:
                    value = arith.evaluate(expr, lookup)
                except arith.ExpressionError as exc:
                    fail(f"derived.{k}", f"{exc} (point {_describe(independent)})")
            else:
                value = expr
            derived_values[k] = value
            scene_overrides[k] = value
        try:
            scene_overrides = _expand_list_items(scene, scene_overrides)
            scene.with_overrides(scene_overrides)
        except SceneError as exc:
            fail(origin, f"point {_describe(independent)}: {exc}")
        key = json.dumps(scene_overrides, sort_keys=True, default=str)
        if key in seen:
            continue  # the same run twice (overlapping grids): keep the first
        seen.add(key)
        points.append(Point(len(points), independent, derived_values, scene_overrides, point_params))
    return Study(
        path=path,
        name=name,
        description=description,
        scene_path=scene_path,
        scene=scene,
        base=base,
        params=params,
        derived=derived,
        points=points,
        metric=metric,
        cost=cost,
        series=series,
        workers=workers_value,
        timeout_s=float(timeout),
        out=Path(out_value),
        swept_keys=swept,
    )


_ITEM = re.compile(r"^(?P<list>[^\[\]]+)\[(?P<index>\d+)\]\.(?P<rest>[^\[\]]+)$")


def _expand_list_items(scene, overrides: dict) -> dict:
    """'initial.bodies[0].particles: 1000' -> the whole 'initial.bodies' list with that entry
    changed (scene overrides address sections by dotted keys; list entries need the list)."""
    out = {k: v for k, v in overrides.items() if not _ITEM.match(k)}
    for key, value in overrides.items():
        match = _ITEM.match(key)
        if not match:
            continue
        name, index, rest = match["list"], int(match["index"]), match["rest"]
        if name not in out:
            try:
                current = scene.get(name)
            except (KeyError, TypeError):
                raise SceneError(f"{key}: '{name}' is not a scene key") from None
            out[name] = copy.deepcopy(current)
        items = out[name]
        if not isinstance(items, list) or not index < len(items) or not isinstance(items[index], dict):
            raise SceneError(
                f"{key}: '{name}' has no entry {index} (a list of {len(items) if isinstance(items, list) else 0} "
                "section(s))"
            )
        items = out[name] = copy.deepcopy(items)
        node = items[index]
        parts = rest.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def _describe(independent: dict) -> str:
    return "(" + ", ".join(f"{k}={_text(v)}" for k, v in independent.items()) + ")" if independent else "(scene as is)"


def _lookup(scene, overrides: dict, derived: dict, params: dict):
    def get(name: str):
        if name.startswith("params."):
            return params[name[len("params.") :]]
        if name in derived:
            return derived[name]
        if name in overrides:
            return overrides[name]
        try:
            value = scene.get(name)
        except (KeyError, TypeError):
            raise KeyError(name) from None
        if isinstance(value, dict) or value is None:
            raise KeyError(name)
        return value

    return get


# --------------------------------------------------------------------------- running


def point_command(study: Study, point: Point, point_dir: Path, overwrite: bool = False) -> list[str]:
    """The point's run; ``overwrite`` where its folder is a marked run folder that kept files
    warpsph did not write (they stay; io/run_folder.py)."""
    cmd = [sys.executable, "-m", "warpsph", str(study.scene_path), "--out", str(point_dir), "--quiet"]
    if overwrite:
        cmd.append("--overwrite")
    for k, v in point.overrides.items():
        cmd += ["--set", f"{k}={_yaml_value(v)}"]
    return cmd


def _status_of(code: int) -> str:
    return {
        0: "completed",
        2: "refused",
        3: "failed",
        4: "output error",
        129: "interrupted",
        130: "interrupted",
        143: "interrupted",
    }.get(code, "error")


def run_point(study: Study, point: Point, point_dir: Path) -> dict:
    """Run one point in its own process; the row of points.csv (see study_report.point_row)."""
    from warpsph.io.run_folder import read_marker
    from warpsph.studies.report import point_row

    point_dir.mkdir(parents=True, exist_ok=True)
    try:
        marked = read_marker(point_dir) == "run"
    except SceneError:  # a damaged marker: the point's run refuses the folder with its own line
        marked = False
    cmd = point_command(study, point, point_dir, overwrite=marked and any(point_dir.iterdir()))
    env = dict(os.environ)
    if "WARPSPH_THREADS" not in env:
        # points run side by side share the cores (parallel.py would give each all of them)
        from warpsph.model.parallel import available_threads

        env["WARPSPH_THREADS"] = str(max(1, available_threads() // study.workers))
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=study.timeout_s, stdin=subprocess.DEVNULL, env=env
        )
        code, stderr = proc.returncode, proc.stderr
        status = _status_of(code)
    except subprocess.TimeoutExpired as exc:
        code, status = None, "timeout"
        stderr = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else exc.stderr or ""
        stderr += f"\nwarpsph study: stopped after {study.timeout_s:g} s (timeout_s)\n"
    process_s = time.perf_counter() - t0
    atomic_write_text(point_dir / "stderr.txt", stderr)
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip() and "CUDA driver" not in ln]
    warnings_ = [ln[len("warpsph: warning: ") :] for ln in lines if ln.startswith("warpsph: warning: ")]
    errors = [ln for ln in lines if not ln.startswith("warpsph: warning: ") and not ln.startswith("warpsph: relax")]
    message = "" if status == "completed" else (errors[-1] if errors else f"exit code {code}")
    if message.startswith("warpsph: "):
        message = message[len("warpsph: ") :]
    row = point_row(study, point, point_dir, status, message, "; ".join(warnings_), process_s)
    atomic_write_text(
        point_dir / "point.json", json.dumps({"command": cmd, "exit_code": code, **row}, indent=2, default=str) + "\n"
    )
    return row


def prepare_out(study: Study, overwrite: bool) -> None:
    """Take the study folder: refuse one that is a link or a file, a non-empty one without
    ``overwrite``, and with it one not marked as a warpsph study; mark it, and on ``overwrite``
    remove only the study's own files (io/run_folder.py: the reports, and in points/NNN the
    study's files and, where a point folder is marked as a run, the run's files)."""
    from warpsph.io import run_folder

    out = study.out
    run_folder.check_new_folder(out, run_folder.STUDY_LAYOUT, overwrite, "study folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # an output that cannot be written: exit 4 (docs/robustness.md)
        raise OutputError(f"cannot create the study folder {out}: {exc.strerror or exc}") from None
    run_folder.write_marker(out, "study")  # before any output
    if overwrite:
        run_folder.remove_outputs(out, run_folder.STUDY_LAYOUT)


def expanded_yaml(study: Study, machine: dict | None = None, started: float | None = None) -> str:
    doc = {
        "name": study.name,
        "machine": machine,
        "started": started,
        "study_file": str(study.path),
        "scene": str(study.scene_path),
        "metric": study.metric,
        "cost": study.cost,
        "workers": study.workers,
        "points": [
            {"index": p.index, "set": p.independent, "derived": p.derived, "overrides": p.overrides}
            for p in study.points
        ],
    }
    return dumps(doc, sort_keys=False)


def run_study(study: Study, overwrite: bool = False, log=None, scheduler: str | None = None) -> list[dict]:
    """Run every point as a task on dask.distributed (``scheduler``'s cluster, or a LocalCluster
    of ``study.workers`` workers; see study_dask) and write the study outputs; returns the rows."""
    from warpsph.studies.dask_points import run_tasks, study_client
    from warpsph.studies.report import write_reports

    log = log or (lambda text: print(text, file=sys.stderr, flush=True))
    n = len(study.points)
    with study_client(study.workers, scheduler) as client:
        prepare_out(study, overwrite)
        started = time.time()
        machine = _machine()
        atomic_write_text(study.out / "study.yaml", expanded_yaml(study, machine, started))
        rows: dict[int, dict] = {}
        where = f"on the Dask cluster at {scheduler}" if scheduler else f"{study.workers} at once"
        log(f"warpsph study {study.name}: {n} point(s), {where}, outputs in {study.out}")

        def one(point, row):
            rows[point.index] = row
            value = row.get(study.metric)
            shown = f", {study.metric} {value:.4g}" if isinstance(value, float) else ""
            cost = row.get(f"{study.cost}_s")
            timing = f" in {cost:.3g} s ({study.cost})" if isinstance(cost, float) else ""
            log(
                f"  [{len(rows)}/{n}] #{point.index} {point.label}: {row['status']}{timing}{shown}"
                + (f" - {row['message']}" if row["message"] else "")
            )
            write_reports(study, _ordered(study, rows), machine, started, partial=True)

        interrupted = False
        try:
            # largest particle counts first (longest-processing-time order shortens the whole study)
            run_tasks(
                client,
                run_point,
                study,
                study.points,
                lambda p: (study.out / "points" / f"{p.index:03d}").resolve(),
                lambda p: _particles(study, p),
                one,
            )
        except KeyboardInterrupt:
            interrupted = True
            log("warpsph study: interrupted; the points not started are cancelled")
    ordered = _ordered(study, rows)
    write_reports(study, ordered, machine, started, partial=interrupted)
    if interrupted:
        raise KeyboardInterrupt
    return ordered


def rewrite_reports(study: Study) -> list[dict]:
    """points.csv, table.md and pareto.png again from each point's point.json (no runs)."""
    from warpsph.studies.report import not_run_row, write_reports

    rows = []
    for p in study.points:
        path = study.out / "points" / f"{p.index:03d}" / "point.json"
        if not path.exists():
            rows.append(not_run_row(study, p))
            continue
        row = json.loads(path.read_text())
        if row.get("label") != p.label:
            raise SceneError(
                f"{path}: belongs to point '{row.get('label')}', not '{p.label}' (the study file changed since it ran)"
            )
        row.pop("command", None)
        row.pop("exit_code", None)
        rows.append(row)
    if not any(r["status"] != "not run" for r in rows):
        raise SceneError(f"{study.out}: no finished point to report (run the study first)")
    expanded = study.out / "study.yaml"
    doc = load_file(expanded, "expanded study") if expanded.exists() else {}
    machine = doc.get("machine") or {**_machine(), "load_at_start": None}
    started = doc.get("started") or (expanded.stat().st_mtime if expanded.exists() else time.time())
    write_reports(study, rows, machine, started)
    return rows


def _particles(study: Study, point: Point) -> float:
    value = point.overrides.get("initial.particles")
    bodies = point.overrides.get("initial.bodies")
    if value is None and isinstance(bodies, list):
        value = sum(b.get("particles", 0) for b in bodies if isinstance(b, dict))
    if value is None:
        try:
            value = study.scene.get("initial.particles")
        except (KeyError, TypeError):
            value = 0
    return float(value) if isinstance(value, (int, float)) else 0.0


def _ordered(study: Study, rows: dict) -> list[dict]:
    from warpsph.studies.report import not_run_row

    return [rows.get(p.index) or not_run_row(study, p) for p in study.points]


def _machine() -> dict:
    import platform

    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    try:
        import warp

        warp_version = warp.__version__
    except Exception:  # noqa: BLE001 - only for the report
        warp_version = "?"
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "warp": warp_version,
        "load_at_start": load,
    }


# --------------------------------------------------------------------------- command line


def _parser():
    p = OneLineParser(
        prog="python -m warpsph study", description="Run a scene at many settings; measure wall time against accuracy."
    )
    p.add_argument("study", help="study file (YAML), e.g. scenes/studies/lab_tube.yaml")
    p.add_argument("--out", help="study folder (default: the file's out, or out/studies/NAME)")
    p.add_argument("--workers", type=int, help="points run at once (default: the file's, or the machine's cores)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the points on this Dask scheduler's cluster (e.g. tcp://host:8786; default: "
        "a LocalCluster of --workers workers); see docs/studies.md",
    )
    p.add_argument("--overwrite", action="store_true", help="replace the outputs of an existing study folder")
    p.add_argument(
        "--list", action="store_true", help="print the expanded points and exit (nothing runs, nothing is written)"
    )
    p.add_argument(
        "--report",
        action="store_true",
        help="rewrite points.csv, table.md and pareto.png from the point folders of a finished study (nothing runs)",
    )
    return p


def main(argv) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.workers is not None and args.workers < 1:
            raise SceneError(f"--workers: expected a whole number >= 1, got {args.workers}")
        if args.scheduler is not None:
            from warpsph.studies.dask_points import check_scheduler

            check_scheduler(args.scheduler)
        study = load_study(args.study, out=args.out, workers=args.workers)
        if args.list:
            for p in study.points:
                extra = (
                    f"  [derived: {', '.join(f'{k}={_text(v)}' for k, v in p.derived.items())}]" if p.derived else ""
                )
                print(f"{p.index:3d}  {p.label}{extra}")
            return 0
        if args.report:
            rows = rewrite_reports(study)
            print(f"study {study.name}: reports rewritten from {study.out / 'points'}")
            return 0
        rows = run_study(study, overwrite=args.overwrite, scheduler=args.scheduler)
    except SceneError as exc:
        print(f"warpsph: error: {exc}", file=sys.stderr)
        return 2
    except OutputError as exc:
        print(f"warpsph: error: {exc}", file=sys.stderr)
        return 4
    except OSError as exc:  # a study file (study.yaml, points/, reports) that cannot be written
        print(
            f"warpsph: error: cannot write {exc.filename or args.out or 'the study folder'}: {exc.strerror or exc}",
            file=sys.stderr,
        )
        return 4
    except KeyboardInterrupt:
        print("warpsph study: interrupted (the points done so far are in the study folder)", file=sys.stderr)
        return 130
    done = sum(r["status"] == "completed" for r in rows)
    print(
        f"study {study.name}: {done} of {len(rows)} point(s) "
        f"completed; {study.out / 'table.md'}, {study.out / 'points.csv'}, {study.out / 'pareto.png'}"
    )
    return 0
