"""What a study records per point, its Pareto front, and its three outputs.

    points.csv   one row per point: settings, status and message, wall times (start-up, stepping,
                 output, total; process = the whole `python -m warpsph` process), particle updates/s,
                 steps, RHS evaluations, and the accuracy figures below
    table.md     the Pareto front, every point, and the knob table (accuracy bought per second)
    pareto.png   error against wall time, log-log; the non-dominated points joined

Accuracy figures (METRICS):

    l1_density, l1_velocity, l1_pressure, l1_internal_energy
        Riemann scenes: particle-mean L1 error against the exact solution at t_end over the
        scene's verification window (summary.json's l1_errors).
    energy_error
        max over the outputs of |E(t) - E(0)| / E_ref: E_ref = |E_grav(0)| with gravity (the
        scale of plots.py), |E(0)| without.
    angular_momentum_error
        planets: max over the outputs of |L(t) - L(0)| / (M sqrt(G M r90(0))), i.e. relative to
        the angular momentum of the whole mass on a circular orbit at body 0's initial r90.
    r90_drift
        planets: max over the outputs of |r90(t) / r90(0) - 1| for body 0.

A point is on the Pareto front when no other completed point has both a lower cost and a lower
error. The knob table takes every pair of completed points that differ in one independent setting
(derived keys follow their rules) and reports, per change of that setting, the median of
    gain = -(log10 error_b - log10 error_a) / (log10 cost_b - log10 cost_a),  cost_b > cost_a,
the decades of error bought per decade of wall time: large is a good buy, <= 0 means the cheaper
setting is at least as accurate.
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
import time
from pathlib import Path

from warpsph.config.params import Params
from warpsph.io.atomic import atomic_path, atomic_write_text
from warpsph.verify.registry import verification_of

L1_METRICS = ("l1_density", "l1_velocity", "l1_pressure", "l1_internal_energy")
PLANET_METRICS = ("angular_momentum_error", "r90_drift")
#: the 3-D verification scenes: |R_s / R_s,exact - 1| (sedov), the largest |E - E_1-D| of the
#: kinetic, thermal and potential energies over the outputs in units of |E_pot(0)| (evrard)
SPHERICAL_METRICS = ("shock_radius_error", "collapse_energy_error")
METRICS = L1_METRICS + ("energy_error",) + PLANET_METRICS + SPHERICAL_METRICS
TIMES = ("startup_s", "stepping_s", "output_s", "total_s", "startup_stepping_s", "process_s")
RUN_COLUMNS = ("particles", "steps", "rhs_evaluations", "rejected_steps") + TIMES + ("particle_updates_per_s",)
METRIC_NAMES = {
    "l1_density": "L1 ρ",
    "l1_velocity": "L1 v",
    "l1_pressure": "L1 p",
    "l1_internal_energy": "L1 e",
    "energy_error": "energy err",
    "angular_momentum_error": "L err",
    "r90_drift": "r90 drift",
    "shock_radius_error": "R_s err",
    "collapse_energy_error": "E vs 1-D",
}
# the Pareto plot's y axis: what the figure is, where the table's short name does not say it
AXIS_LABELS = {
    "l1_density": "L1 density",
    "shock_radius_error": "shock radius error |R_s / R_s,exact − 1|",
    "collapse_energy_error": "largest |E − E_1-D| of E_kin, E_th, E_pot over the outputs [|E_pot(0)|]",
}


def default_metric(params: Params) -> str:
    """A study's accuracy metric where it names none: its verification's, else the energy error."""
    check = verification_of(params)
    return "energy_error" if check is None else check.study_metric


def metric_columns(study) -> tuple:
    if Params.from_scene(study.scene).initial.has_bodies:
        return ("energy_error", "relative_energy_change") + PLANET_METRICS
    return L1_METRICS + ("energy_error", "relative_energy_change") + SPHERICAL_METRICS


def columns(study) -> list[str]:
    derived = [k for k in study.derived if k not in study.swept_keys]
    return [
        "index",
        "label",
        "status",
        *study.swept_keys,
        *derived,
        *RUN_COLUMNS,
        *metric_columns(study),
        "on_front",
        "warnings",
        "message",
    ]


# --------------------------------------------------------------------------- one point


def not_run_row(study, point) -> dict:
    row = {c: None for c in columns(study)}
    row.update(_settings(study, point), status="not run", message="", warnings="")
    return row


def _settings(study, point) -> dict:
    out = {"index": point.index, "label": point.label}
    for k in study.swept_keys:
        if k in point.independent:
            out[k] = point.independent[k]
    out.update({k: v for k, v in point.derived.items() if k not in study.swept_keys})
    return out


def point_row(study, point, point_dir: Path, status: str, message: str, warnings: str, process_s: float) -> dict:
    row = {c: None for c in columns(study)}
    row.update(_settings(study, point), status=status, message=message, warnings=warnings, process_s=process_s)
    summary_path = point_dir / "summary.json"
    if status != "completed" or not summary_path.exists():
        return row
    summary = json.loads(summary_path.read_text())
    wall = summary.get("wall_time_s", {})
    row.update(
        particles=summary.get("particles"),
        steps=summary.get("steps"),
        rhs_evaluations=summary.get("rhs_evaluations"),
        rejected_steps=summary.get("rejected_steps"),
        startup_s=wall.get("startup"),
        stepping_s=wall.get("stepping"),
        output_s=wall.get("output"),
        total_s=wall.get("total"),
        startup_stepping_s=(wall["startup"] + wall["stepping"]) if "startup" in wall and "stepping" in wall else None,
        particle_updates_per_s=summary.get("particle_updates_per_s"),
        relative_energy_change=summary.get("relative_energy_change"),
    )
    for q, v in (summary.get("l1_errors") or {}).items():
        row[f"l1_{q}"] = v
    row.update(spherical_metrics(summary))
    rows = _diagnostics(point_dir / "diagnostics.csv")
    if rows:
        row.update(diagnostic_metrics(rows, Params.from_scene(study.scene.with_overrides(point.overrides))))
    return row


def spherical_metrics(summary: dict) -> dict:
    """The Sedov and Evrard figures of a summary (see SPHERICAL_METRICS); l1_velocity is the
    radial velocity's for the blast."""
    out = {}
    sedov = summary.get("sedov")
    if sedov:
        l1 = sedov["l1_errors"]
        out.update(l1_density=l1["density"], l1_velocity=l1["radial_velocity"], l1_pressure=l1["pressure"])
        out["shock_radius_error"] = abs(sedov["shock_radius_relative_error"])
    collapse = summary.get("spherical_collapse")
    if collapse:
        out["collapse_energy_error"] = (
            max(
                abs(row[q] - row[f"{q}_reference"])
                for row in collapse["energies"]
                for q in ("kinetic", "thermal", "potential")
            )
            / collapse["energy_scale"]
        )
    return out


def _diagnostics(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]


def diagnostic_metrics(rows: list[dict], params: Params) -> dict:
    """energy_error (all scenes); angular_momentum_error and r90_drift (planets), from the
    diagnostics rows of a run (diagnostics.csv or RunResult.diagnostics)."""
    first = rows[0]
    e_grav0 = abs(first.get("gravitational_energy", 0.0))
    e_ref = e_grav0 if e_grav0 > 0 else abs(first["total_energy"])
    out = {
        "energy_error": max(abs(r["total_energy"] - first["total_energy"]) for r in rows) / e_ref if e_ref > 0 else None
    }
    if params.initial.has_bodies and "r90_body0" in first:
        r90 = first["r90_body0"]
        out["r90_drift"] = max(abs(r["r90_body0"] / r90 - 1.0) for r in rows)
        mass = first.get("total_mass") or total_mass(params)
        G = params.gravity.G
        l_ref = mass * math.sqrt(G * mass * r90)
        L0 = [first[f"angular_momentum_{c}"] for c in "xyz"]
        out["angular_momentum_error"] = (
            max(math.dist([r[f"angular_momentum_{c}"] for c in "xyz"], L0) for r in rows) / l_ref
        )
    return out


def total_mass(params: Params) -> float:
    """Mass of all bodies of a planet scene [kg]: the polytropes' mass keys, the files' particles."""
    total = 0.0
    for k, body in enumerate(params.initial.bodies):
        if body.source == "polytrope":
            total += body.mass
        else:
            from warpsph.initial.planets import load_body

            total += load_body(params, k).mass
    return total


# --------------------------------------------------------------------------- the front and the knobs


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def pareto_front(rows: list[dict], metric: str, cost: str) -> list[int]:
    """Indices of the completed points not dominated in (cost, error), ordered by cost."""
    pts = [
        r
        for r in rows
        if r["status"] == "completed" and _finite(r.get(metric)) and _finite(r.get(f"{cost}_s")) and r[metric] > 0
    ]
    pts.sort(key=lambda r: (r[f"{cost}_s"], r[metric]))
    front, best = [], math.inf
    for r in pts:
        if r[metric] < best:
            front.append(r["index"])
            best = r[metric]
    return front


def knob_effects(study, rows: list[dict]) -> list[dict]:
    """Per (setting, from -> to): median cost ratio, error ratio and gain over the pairs of
    completed points that differ in that one independent setting. A setting a point does not
    vary takes its effective value (params default, base, scene), so a point that sets
    integrator.rtol: 1e-4 pairs with one that leaves the scene's 1e-3. From -> to runs in
    ascending order of numbers, else in the order the values first appear in the study."""
    metric, cost = study.metric, f"{study.cost}_s"
    by_index = {p.index: p for p in study.points}
    done = [
        r
        for r in rows
        if r["status"] == "completed"
        and _finite(r.get(metric))
        and r[metric] > 0
        and _finite(r.get(cost))
        and r[cost] > 0
    ]
    keys = list(study.swept_keys)
    effective = {r["index"]: {k: _effective(study, by_index[r["index"]], k) for k in keys} for r in done}
    order = {k: _value_order(study, k) for k in keys}
    groups: dict[tuple, list] = {}
    for a_i, a in enumerate(done):
        for b in done[a_i + 1 :]:
            ea, eb = effective[a["index"]], effective[b["index"]]
            diff = [k for k in keys if _key(ea[k]) != _key(eb[k])]
            if len(diff) != 1:
                continue
            k = diff[0]
            lo, hi = (a, b) if order[k](ea[k]) < order[k](eb[k]) else (b, a)
            dc = math.log10(hi[cost] / lo[cost])
            de = math.log10(hi[metric] / lo[metric])
            gain = -de / dc if abs(dc) > 0.02 else None  # within 5 % in cost: no slope
            change = f"{_show(effective[lo['index']][k])} → {_show(effective[hi['index']][k])}"
            groups.setdefault((k, change), []).append((hi[cost] / lo[cost], hi[metric] / lo[metric], gain))
    out = []
    for (k, change), vals in groups.items():
        gains = [g for _, _, g in vals if g is not None]
        out.append(
            {
                "setting": k,
                "change": change,
                "pairs": len(vals),
                "cost_ratio": statistics.median(v[0] for v in vals),
                "error_ratio": statistics.median(v[1] for v in vals),
                "gain": statistics.median(gains) if gains else None,
            }
        )
        out[-1]["verdict"] = _verdict(out[-1]["cost_ratio"], out[-1]["error_ratio"])
    out.sort(key=lambda r: (-(r["gain"] if r["gain"] is not None else -math.inf), r["setting"]))
    return out


def _verdict(cost_ratio: float, error_ratio: float) -> str:
    if abs(math.log(error_ratio)) < 0.02:
        what = "no accuracy change"
        return what + (", costlier" if cost_ratio > 1.05 else ", cheaper" if cost_ratio < 0.95 else "")
    if error_ratio < 1:
        return "buys accuracy" if cost_ratio > 1.05 else "more accurate, no dearer"
    return (
        "costlier and less accurate"
        if cost_ratio > 1.05
        else "saves time, costs accuracy"
        if cost_ratio < 0.95
        else "less accurate"
    )


def _effective(study, point, key):
    if key in point.independent:
        return point.independent[key]
    if key.startswith("params."):
        return point.params.get(key[len("params.") :])
    if key in point.overrides:
        return point.overrides[key]
    try:
        return study.scene.get(key)
    except (KeyError, TypeError):
        return None


def _key(value):
    return json.dumps(value, sort_keys=True, default=str)


def _value_order(study, key):
    seen = []
    for p in study.points:
        v = _key(_effective(study, p, key))
        if v not in seen:
            seen.append(v)

    def rank(value):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return (0, float(value))
        k = _key(value)
        return (1, seen.index(k) if k in seen else len(seen))

    return rank


def _show(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


# --------------------------------------------------------------------------- outputs


def _fmt(v, digits=4) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else ""
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def write_reports(study, rows: list[dict], machine: dict, started: float, partial: bool = False) -> None:
    front = pareto_front(rows, study.metric, study.cost)
    for r in rows:
        r["on_front"] = r["index"] in front
    _write_csv(study.out / "points.csv", columns(study), rows)
    atomic_write_text(study.out / "table.md", markdown(study, rows, front, machine, started, partial))
    if not partial:
        plot_pareto(study, rows, front, study.out / "pareto.png")


def _write_csv(path: Path, cols: list[str], rows: list[dict]) -> None:
    buffer = io.StringIO()
    w = csv.DictWriter(buffer, fieldnames=cols, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow(
            {k: (f"{v:.6e}" if isinstance(v, float) else ("" if v is None else v)) for k, v in r.items() if k in cols}
        )
    atomic_write_text(path, buffer.getvalue())


def markdown(study, rows, front, machine, started, partial=False) -> str:
    metric, cost = study.metric, study.cost
    by_index = {r["index"]: r for r in rows}
    mcols = metric_columns(study)
    lines = [
        f"# Study `{study.name}`" + (" (incomplete)" if partial else ""),
        "",
        f"{study.description}".strip(),
        "",
        f"Scene `{study.scene_path.name}`; {len(rows)} point(s); accuracy `{metric}`, "
        f"cost `{cost}` wall time [s]. Machine: {machine.get('processor')}, {machine.get('cores')} "
        f"cores, {machine.get('platform')}, Python {machine.get('python')}, "
        f"Warp {machine.get('warp')}; {study.workers} point(s) at once; load average at "
        f"start {_fmt(machine.get('load_at_start'), 3)}; "
        f"started {time.strftime('%Y-%m-%d %H:%M', time.localtime(started))}.",
        "",
        "## Pareto front",
        "",
        "No other point is both faster and more accurate.",
        "",
        f"| # | settings | {cost} s | {METRIC_NAMES.get(metric, metric)} | particle updates/s |",
        "|---|---|---|---|---|",
    ]
    for i in front:
        r = by_index[i]
        lines.append(
            f"| {i} | {r['label']} | {_fmt(r.get(cost + '_s'), 3)} | {_fmt(r.get(metric))} "
            f"| {_fmt(r.get('particle_updates_per_s'), 3)} |"
        )
    lines += [
        "",
        "## All points",
        "",
        "| # | settings | status | N | steps | RHS | start-up s | stepping s | total s | updates/s | "
        + " | ".join(METRIC_NAMES.get(c, c) for c in mcols if c != "relative_energy_change")
        + " | front |",
        "|---|---|---|---|---|---|---|---|---|---|"
        + "---|" * len([c for c in mcols if c != "relative_energy_change"])
        + "---|",
    ]
    for r in rows:
        status = r["status"] if r["status"] == "completed" else f"**{r['status']}**"
        cells = [
            str(r["index"]),
            r["label"],
            status,
            _fmt(r.get("particles")),
            _fmt(r.get("steps")),
            _fmt(r.get("rhs_evaluations")),
            _fmt(r.get("startup_s"), 3),
            _fmt(r.get("stepping_s"), 3),
            _fmt(r.get("total_s"), 3),
            _fmt(r.get("particle_updates_per_s"), 3),
        ]
        cells += [_fmt(r.get(c)) for c in mcols if c != "relative_energy_change"]
        cells.append("★" if r.get("on_front") else "")
        lines.append("| " + " | ".join(cells) + " |")
    failed = [r for r in rows if r["status"] not in ("completed", "not run")]
    if failed:
        lines += ["", "Points that did not complete:", ""]
        lines += [f"- #{r['index']} {r['label']}: {r['status']}: {r['message']}" for r in failed]
    warned = [r for r in rows if r.get("warnings")]
    if warned:
        lines += ["", "Warnings:", ""]
        lines += [f"- #{r['index']} {r['label']}: {r['warnings']}" for r in warned]
    knobs = knob_effects(study, rows)
    if knobs:
        lines += [
            "",
            "## Knobs: accuracy bought per second",
            "",
            "Pairs of completed points that differ in one setting (derived keys follow it). gain = decades "
            f"of {METRIC_NAMES.get(metric, metric)} reduction per decade of extra {cost} time (median over pairs); "
            "≤ 0: the cheaper setting is at least as accurate.",
            "",
            "| setting | change | pairs | cost × | error × | gain | verdict |",
            "|---|---|---|---|---|---|---|",
        ]
        for k in knobs:
            lines.append(
                f"| {k['setting']} | {k['change']} | {k['pairs']} | {_fmt(k['cost_ratio'], 3)} "
                f"| {_fmt(k['error_ratio'], 3)} | {_fmt(k['gain'], 2)} | {k['verdict']} |"
            )
    return "\n".join(lines) + "\n"


def plot_pareto(study, rows, front, path: Path) -> Path:
    """Error against wall time (log-log): series joined thinly, the front as a thick black line."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    metric, cost = study.metric, f"{study.cost}_s"
    by_point = {p.index: p for p in study.points}
    done = [
        r
        for r in rows
        if r["status"] == "completed"
        and _finite(r.get(metric))
        and _finite(r.get(cost))
        and r[metric] > 0
        and r[cost] > 0
    ]
    fig = Figure(figsize=(12, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    series: dict[str, list] = {}
    for r in done:
        ind = by_point[r["index"]].independent
        key = ", ".join(f"{_short(k)}={_show(v)}" for k, v in ind.items() if k != study.series) or "scene"
        series.setdefault(key, []).append(r)
    markers = "osD^v<>phX*"
    for n, (key, pts) in enumerate(sorted(series.items())):
        if study.series:
            pts.sort(key=lambda r: _sortable(by_point[r["index"]].independent.get(study.series)))
        ax.plot(
            [r[cost] for r in pts],
            [r[metric] for r in pts],
            marker=markers[n % len(markers)],
            ms=5,
            lw=0.8,
            alpha=0.8,
            label=key,
        )
    by_index = {r["index"]: r for r in done}
    fx = [by_index[i][cost] for i in front]
    fy = [by_index[i][metric] for i in front]
    if fx:
        ax.plot(fx, fy, color="k", lw=2.2, zorder=5, label="Pareto front")
        ax.scatter(fx, fy, s=90, facecolors="none", edgecolors="k", zorder=6)
        for i, x, y in zip(front, fx, fy):
            ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(5, 4), fontsize=7)
    if study.series and len(done) <= 24:  # each point's series value, so the plot reads without the table
        for r in done:
            if study.series == "initial.particles" and r.get("particles"):
                text = f"N={r['particles']}"  # the count the lattice made, not the one asked for
            else:
                text = f"{_short(study.series)}={_show(by_point[r['index']].independent.get(study.series))}"
            ax.annotate(
                text, (r[cost], r[metric]), textcoords="offset points", xytext=(5, -9), fontsize=6, color="0.35"
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"{study.cost} wall time [s]")
    ax.set_ylabel(AXIS_LABELS.get(metric, METRIC_NAMES.get(metric, metric)))
    series_note = f"; lines join points along {study.series}" if study.series else ""
    ax.set_title(f"{study.name}: {metric} against {study.cost} wall time{series_note}", fontsize=10)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    if done:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        ax.text(0.5, 0.5, "no completed point", transform=ax.transAxes, ha="center")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path


def _short(key: str) -> str:
    return key.split(".")[-1]


def _sortable(v):
    return (0, v) if isinstance(v, (int, float)) else (1, str(v))
