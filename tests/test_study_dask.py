"""Study points as dask.distributed tasks: on a running cluster (--scheduler) as on the default
LocalCluster; an unreachable scheduler is refused before anything is written.

Tiny tubes (100 particles, t = 0.01), so each point's process takes ~2 s.
"""

import csv
import textwrap

import pytest
from conftest import SCENES

from warpsph import cli
from warpsph.studies.study import load_study, run_point

distributed = pytest.importorskip("distributed")
cloudpickle = pytest.importorskip("cloudpickle")

SOD = (SCENES / "sod.yaml").resolve()
TINY = """
    base: {time.t_end: 0.01, time.output_interval: 0.01, integrator.method: leapfrog, hydro.smoothing.length: 0.04}
    sweep: {initial.particles: [100, 120]}
    workers: 2
"""


def test_points_run_as_tasks_on_the_given_scheduler(tmp_path, capsys):
    path = tmp_path / "study.yaml"
    path.write_text(f"scene: {SOD}\n" + textwrap.dedent(TINY))
    out = tmp_path / "out"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        code = cli.main(["study", str(path), "--out", str(out), "--scheduler", cluster.scheduler_address])
        prefixes = set(cluster.scheduler.task_prefixes)
    err = capsys.readouterr().err
    assert code == 0, err
    assert "on the Dask cluster at" in err
    # each point was a run_point task of that scheduler, gathered into points.csv as without Dask
    assert "run_point" in prefixes
    with open(out / "points.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["initial.particles"], r["status"]) for r in rows] == [("100", "completed"), ("120", "completed")]
    assert all(float(r["l1_density"]) > 0 for r in rows)


def test_a_point_task_travels_to_a_remote_worker(tmp_path):
    """What a remote worker receives (cloudpickle of run_point and its arguments) round-trips."""
    path = tmp_path / "study.yaml"
    path.write_text(f"scene: {SOD}\n" + textwrap.dedent(TINY))
    study = load_study(path)
    func, study2, point = cloudpickle.loads(cloudpickle.dumps((run_point, study, study.points[0])))
    assert func is run_point and point.overrides == study.points[0].overrides
    assert study2.scene_path == study.scene_path and study2.timeout_s == study.timeout_s


def test_unreachable_scheduler_is_refused_and_nothing_written(tmp_path, capsys, monkeypatch):
    import warpsph.studies.dask_points as sd

    monkeypatch.setattr(sd, "CONNECT_TIMEOUT_S", 1)
    path = tmp_path / "study.yaml"
    path.write_text(f"scene: {SOD}\n" + textwrap.dedent(TINY))
    out = tmp_path / "out"
    code = cli.main(["study", str(path), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith(
        "warpsph: error: --scheduler tcp://127.0.0.1:9: cannot connect to a Dask scheduler"
    )
    assert not out.exists()


STARTED = []


def _record_start(study, point, point_dir):
    STARTED.append(point)
    return {"index": point}


def test_points_start_largest_first_on_one_worker():
    """run_tasks runs higher-priority points first (the study gives the particle count): on one
    single-threaded worker the start order is the priority order exactly, the first submitted
    point included (a worker takes tasks as they arrive)."""
    from warpsph.studies.dask_points import run_tasks

    STARTED.clear()
    points = [0, 1, 2, 3, 4, 5]
    priority = {0: 4096, 1: 4096, 2: 4096, 3: 10648, 4: 64000, 5: 32768}
    rows = []
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            run_tasks(
                client,
                _record_start,
                None,
                points,
                lambda p: None,
                lambda p: priority[p],
                lambda p, row: rows.append(p),
            )
    assert STARTED == [4, 5, 3, 0, 1, 2]
    assert sorted(rows) == points
