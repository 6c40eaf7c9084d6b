"""The study runner (python -m warpsph study): expansion, validation, parallel points, outputs.

Bad study files behave like bad scenes: one line naming the file and key, exit 2, nothing
written. A point that fails, is refused or runs too long is recorded with its message; the study
goes on. The end-to-end runs use tiny tubes (100-200 particles, t = 0.05) so that the whole file
stays within ~30 s on two cores (each point is a fresh `python -m warpsph` process, ~2 s).
"""

import csv
import json
import textwrap

import pytest
from conftest import SCENES

import warpsph
from warpsph import cli
from warpsph.config.params import Params
from warpsph.errors import SceneError
from warpsph.studies.arith import ExpressionError, evaluate, names
from warpsph.studies.report import diagnostic_metrics, pareto_front
from warpsph.studies.study import load_study

SOD = (SCENES / "sod.yaml").resolve()
QUICK = SCENES / "studies" / "quick.yaml"


def study_file(tmp_path, text, name="study.yaml"):
    path = tmp_path / name
    path.write_text(f"scene: {SOD}\n" + textwrap.dedent(text))
    return path


def run_cli(capsys, *args):
    code = cli.main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def read_points(out):
    with open(out / "points.csv", newline="") as f:
        return list(csv.DictReader(f))


# --------------------------------------------------------------------------- expansion


def test_grid_union_points_and_derived_rules(tmp_path):
    path = study_file(
        tmp_path,
        """
        params: {f: 1.0}
        derived:
          hydro.smoothing.length: "params.f * 0.01 * 400 / initial.particles"
        sweep:
          - initial.particles: [400, 800]
            integrator.method: [leapfrog, rk45]
          - initial.particles: [400]
            integrator.method: [leapfrog]          # the same run as the first grid's first point
            params.f: [1.0, 2.0]
        points:
          - {initial.particles: 800, integrator.method: rk4, hydro.smoothing.length: 0.003}
    """,
    )
    study = load_study(path)
    labels = [p.label for p in study.points]
    # 2 x 2 grid, then the second grid minus its duplicate of point 0 (f = 1 is the default), then the point
    assert len(study.points) == 4 + 1 + 1, labels
    assert study.points[0].derived == {"hydro.smoothing.length": 0.01}
    assert study.points[2].derived == {"hydro.smoothing.length": 0.005}
    assert study.points[4].independent["params.f"] == 2.0 and study.points[4].derived[
        "hydro.smoothing.length"
    ] == pytest.approx(0.02)
    explicit = study.points[5]
    assert explicit.derived == {} and explicit.overrides["hydro.smoothing.length"] == 0.003  # a point's own value wins
    assert explicit.overrides["output.vtk"] is False and explicit.overrides["output.snapshots"] is False  # default base
    assert explicit.overrides["checkpoints.wall_interval"] is None
    assert study.metric == "l1_density" and study.series == "initial.particles"


def test_list_prints_points_and_writes_nothing(tmp_path, capsys):
    code, out, _ = run_cli(capsys, "study", QUICK, "--list", "--out", tmp_path / "never")
    assert code == 0
    assert "particles=200 method=rk45" in out and "hydro.smoothing.length=0.02" in out
    assert not (tmp_path / "never").exists()


BAD_STUDIES = {
    "unknown top-level key": ("sweeps: {initial.particles: [400]}\n", "sweeps: unknown key (did you mean 'sweep'?)"),
    "sweep value not a list": (
        "sweep: {initial.particles: 400}\n",
        "sweep.initial.particles: expected a non-empty list of values",
    ),
    "unknown scene key": (
        "sweep: {initial.particels: [400]}\n",
        "initial.particels: unknown key (did you mean 'particles'?)",
    ),
    "invalid combination": (
        "points: [{integrator.method: rk45, integrator.dt: 0.001}]\n",
        "points[0]: point (integrator.method=rk45, integrator.dt=0.001): integrator.dt: rk45 chooses its own step",
    ),
    "out of range": ("sweep: {hydro.viscosity.alpha: [1.0, -1.0]}\n", "hydro.viscosity.alpha: must be >= 0"),
    "unsafe expression": (
        "derived: {hydro.smoothing.length: \"__import__('os').getcwd()\"}\n",
        "derived.hydro.smoothing.length: Call is not allowed",
    ),
    "expression name": (
        'derived: {hydro.smoothing.length: "0.01 * 400 / initial.particle"}\n',
        "derived.hydro.smoothing.length: unknown name 'initial.particle'",
    ),
    "undeclared param": ("sweep: {params.h: [1.0]}\n", "'params.h' is not declared under params"),
    "bad metric": ("metric: l2_density\n", "metric: expected one of l1_density"),
    "bad workers": ("workers: 0\n", "workers: expected a whole number >= 1"),
    "bad cost": ("cost: cpu\n", "cost: expected one of total, stepping, startup_stepping"),
}


@pytest.mark.parametrize("case", sorted(BAD_STUDIES))
def test_bad_study_exit_2_one_line_nothing_written(case, tmp_path, capsys):
    text, expected = BAD_STUDIES[case]
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "study", study_file(tmp_path, text), "--out", out)
    assert code == 2, err
    assert expected in err, err
    assert err.count("\n") == 1 and err.startswith("warpsph: error: ") and "Traceback" not in err
    assert not out.exists()


def test_missing_scene_and_missing_study(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text("scene: nope.yaml\n")
    code, _, err = run_cli(capsys, "study", tmp_path / "s.yaml")
    assert code == 2 and "scene: " in err and "nope.yaml: no such scene file" in err
    code, _, err = run_cli(capsys, "study", tmp_path / "absent.yaml")
    assert code == 2 and "no such study file" in err


def test_existing_study_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "precious.txt").write_text("keep me")
    code, _, err = run_cli(capsys, "study", QUICK, "--out", out)
    assert code == 2 and "exists and is not empty" in err and "--overwrite" in err
    assert [p.name for p in out.iterdir()] == ["precious.txt"]


# --------------------------------------------------------------------------- the small pieces


def test_arithmetic_is_evaluated_without_eval():
    values = {"initial.particles": 1600, "params.f": 4.0}
    assert evaluate("0.01 * 400 / initial.particles", values.__getitem__) == pytest.approx(0.0025)
    assert evaluate("sqrt(params.f) * max(1, 2) - -1", values.__getitem__) == 5.0
    assert names("min(params.f, initial.particles) ** 2") == ["params.f", "initial.particles"]
    for bad in (
        "().__class__",
        "x[0]",
        "9 ** 9 ** 9",
        "1 / 0",
        "'text'",
        "lambda: 1",
        "open('f')",
        "initial.particles.real",
    ):
        with pytest.raises(ExpressionError):
            evaluate(bad, values.__getitem__)


def test_pareto_front_keeps_only_non_dominated_points():
    rows = [
        {"index": 0, "status": "completed", "total_s": 1.0, "l1_density": 0.10},
        {"index": 1, "status": "completed", "total_s": 2.0, "l1_density": 0.05},
        {"index": 2, "status": "completed", "total_s": 3.0, "l1_density": 0.07},  # dominated by 1
        {"index": 3, "status": "completed", "total_s": 4.0, "l1_density": 0.01},
        {"index": 4, "status": "failed", "total_s": 0.1, "l1_density": None},
        {"index": 5, "status": "completed", "total_s": 0.5, "l1_density": 0.2},
    ]
    assert pareto_front(rows, "l1_density", "total") == [5, 0, 1, 3]


def test_planet_metrics_are_relative_to_stated_scales():
    """energy error relative to |E_grav(0)|, L error to M sqrt(G M r90(0)), r90 drift relative."""
    scene = warpsph.load_scene(SCENES / "planet.yaml")
    M, G, r90 = 1.7507e27, 6.674e-11, 4.0e7
    l_ref = M * (G * M * r90) ** 0.5
    rows = [
        {
            "total_energy": -1.0e35,
            "gravitational_energy": -4.0e35,
            "angular_momentum_x": 0.0,
            "angular_momentum_y": 0.0,
            "angular_momentum_z": 0.0,
            "r90_body0": r90,
        },
        {
            "total_energy": -0.99e35,
            "gravitational_energy": -4.0e35,
            "angular_momentum_x": 3e-6 * l_ref,
            "angular_momentum_y": 4e-6 * l_ref,
            "angular_momentum_z": 0.0,
            "r90_body0": 1.02 * r90,
        },
    ]
    m = diagnostic_metrics(rows, Params.from_scene(scene))
    assert m["energy_error"] == pytest.approx(0.01e35 / 4.0e35)
    assert m["angular_momentum_error"] == pytest.approx(5e-6)
    assert m["r90_drift"] == pytest.approx(0.02)


# --------------------------------------------------------------------------- end to end


def test_quick_study_end_to_end(tmp_path, capsys):
    """4 points in 2 processes at once: CSV, table, plot, per-point summaries; the study's
    numbers are the run's numbers (CPU runs are bitwise reproducible)."""
    out = tmp_path / "quick"
    code, stdout, err = run_cli(capsys, "study", QUICK, "--out", out)
    assert code == 0, err
    assert "4 of 4 point(s) completed" in stdout
    rows = read_points(out)
    assert [r["status"] for r in rows] == ["completed"] * 4
    for column in (
        "initial.particles",
        "integrator.method",
        "hydro.smoothing.length",
        "startup_s",
        "stepping_s",
        "total_s",
        "particle_updates_per_s",
        "steps",
        "rhs_evaluations",
        "l1_density",
        "l1_velocity",
        "l1_pressure",
        "energy_error",
        "on_front",
    ):
        assert column in rows[0], column
    for r in rows:
        assert float(r["stepping_s"]) > 0 and float(r["startup_s"]) > 0 and float(r["particle_updates_per_s"]) > 0
        summary = json.loads((out / "points" / f"{int(r['index']):03d}" / "summary.json").read_text())
        assert summary["status"] == "completed" and summary["particles"] == int(r["initial.particles"])
    assert any(r["on_front"] == "True" for r in rows)
    table = (out / "table.md").read_text()
    assert "## Pareto front" in table and "## All points" in table and "## Knobs" in table
    assert (out / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # --report rewrites the outputs from the point folders, identically, running nothing
    (out / "table.md").unlink()
    assert run_cli(capsys, "study", QUICK, "--out", out, "--report")[0] == 0
    assert (out / "table.md").read_text() == table
    # the same point, run here directly
    direct = warpsph.run(
        warpsph.load_scene(
            SOD,
            {
                "initial.particles": 200,
                "integrator.method": "leapfrog",
                "hydro.smoothing.length": 0.02,
                "time.t_end": 0.05,
                "time.output_interval": 0.025,
            },
        )
    )
    row = next(r for r in rows if r["initial.particles"] == "200" and r["integrator.method"] == "leapfrog")
    assert float(row["l1_density"]) == pytest.approx(direct.summary["l1_errors"]["density"], rel=1e-6)
    assert int(row["steps"]) == direct.summary["steps"]


def test_failing_refused_and_slow_points_are_recorded(tmp_path, capsys):
    """A blow-up (exit 3), a refused fixed dt (exit 2 at run time) and a completed point; the
    study completes and records each with its message. Leapfrog at dt = 0.006 (5.2x the Courant
    limit 0.00115) blows up at step 5; dt = 0.005 (4.3x) is refused (leapfrog survives 3.5x)."""
    path = study_file(
        tmp_path,
        """
        base: {time.t_end: 0.03, time.output_interval: 0.012, integrator.method: leapfrog}
        points:
          - {integrator.dt: 0.006, integrator.allow_unstable_dt: true}
          - {integrator.dt: 0.005}
          - {integrator.dt: 0.001}
        workers: 2
    """,
    )
    out = tmp_path / "out"
    code, stdout, err = run_cli(capsys, "study", path, "--out", out)
    assert code == 0, err
    rows = read_points(out)
    assert [r["status"] for r in rows] == ["failed", "refused", "completed"]
    assert "numerical failure at step 5, t = 0.03: velocity is non-finite" in rows[0]["message"]
    assert "Courant limit 0.00115" in rows[1]["message"] and "allow_unstable_dt" in rows[1]["message"]
    assert rows[2]["message"] == "" and float(rows[2]["l1_density"]) > 0
    assert "exceeds the Courant limit" in rows[0]["warnings"]
    assert "failed" in (out / "table.md").read_text()
    assert json.loads((out / "points" / "000" / "summary.json").read_text())["status"] == "failed"


def test_point_over_its_timeout_is_stopped_not_waited_for(tmp_path, capsys):
    path = study_file(tmp_path, "timeout_s: 0.5\n")
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "study", path, "--out", out)
    assert code == 0, err
    (row,) = read_points(out)
    assert row["status"] == "timeout" and "0.5 s" in (out / "points" / "000" / "stderr.txt").read_text()


def test_overwrite_replaces_a_study(tmp_path, capsys):
    path = study_file(tmp_path, "base: {time.t_end: 0.01, time.output_interval: 0.01, integrator.method: leapfrog}\n")
    out = tmp_path / "out"
    assert run_cli(capsys, "study", path, "--out", out)[0] == 0
    (out / "points" / "000" / "notes.txt").write_text("mine")  # a file no study wrote
    old_summary = (out / "points" / "000" / "summary.json").read_text()
    assert run_cli(capsys, "study", path, "--out", out)[0] == 2
    assert run_cli(capsys, "study", path, "--out", out, "--overwrite")[0] == 0
    assert (out / "points" / "000" / "notes.txt").read_text() == "mine"  # kept; the point ran again beside it
    assert (out / "points" / "000" / "summary.json").read_text() != old_summary
    assert read_points(out)[0]["status"] == "completed"


def test_load_study_raises_scene_error(tmp_path):
    with pytest.raises(SceneError, match="sweep: empty grid"):
        load_study(study_file(tmp_path, "sweep: {}\n"))


def test_list_entries_are_swept_through_the_whole_list():
    """initial.bodies[0].particles: the point overrides the whole bodies list, with that entry
    changed and the rest as the scene has it (the planet study sweeps the particle count so)."""
    study = load_study(SCENES / "studies" / "planet.yaml")
    point = next(p for p in study.points if p.independent.get("initial.bodies[0].particles") == 1000)
    (body,) = point.overrides["initial.bodies"]
    assert body["particles"] == 1000 and body["mass"] == pytest.approx(1.7507e27) and body["source"] == "polytrope"
    assert point.label.startswith("particles=1000 ")
    assert study.metric == "energy_error" and study.cost == "stepping"
    scene = study.scene.with_overrides(point.overrides)
    assert scene["initial"]["bodies"][0]["particles"] == 1000


def test_shipped_study_files_validate():
    for path in sorted((SCENES / "studies").glob("*.yaml")):
        study = load_study(path)
        assert study.points, path
    lab = load_study(SCENES / "studies" / "lab_tube.yaml")
    counts = sorted({p.overrides["initial.particles"] for p in lab.points})
    assert counts[0] == 400 and counts[-1] >= 25600
    for p in lab.points:  # h = 0.01 * 400 / N (times h_factor)
        assert p.overrides["hydro.smoothing.length"] == pytest.approx(
            p.params["h_factor"] * 4.0 / p.overrides["initial.particles"]
        )
