"""Where a study's points run: tasks on a dask.distributed cluster.

    python -m warpsph study STUDY.yaml                               # a LocalCluster, `workers` at once
    python -m warpsph study STUDY.yaml --scheduler tcp://HOST:8786   # a running Dask cluster

Each point is one task, :func:`warpsph.studies.study.run_point`: on its worker it runs the point's own
``python -m warpsph SCENE --out DIR/points/NNN --set ...`` process (with the study's timeout) and
returns the point's row; the rows are gathered here as they finish. So the study folder must be
on a file system the workers share (any cluster's home or project space; trivially so for the
LocalCluster), and warpsph must be importable where the workers run. Running a study on a SLURM
cluster with dask-jobqueue: docs/studies.md.

The LocalCluster runs ``workers`` single-threaded workers in this process (each task only waits on
its point's process), without a dashboard.
"""

from __future__ import annotations

import contextlib
import logging

from warpsph.config.yaml_safe import cut, short
from warpsph.errors import SceneError

CONNECT_TIMEOUT_S = 10

#: the address schemes of ``--scheduler`` (no scheme: tcp; inproc: a cluster in this process, as
#: in library use and tests). tls:// and wss:// need certificates (a distributed.Security object,
#: not set up here), ucx:// the UCX-Py package: refused rather than left to dask's TypeErrors.
SCHEDULER_SCHEMES = ("tcp", "ws", "inproc")


def check_scheduler(address: str) -> None:
    """Refuse (SceneError, exit 2) a ``--scheduler`` address of a scheme warpsph cannot connect
    with, before anything is written."""
    scheme, rest = address.split("://", 1) if "://" in address else ("tcp", address)
    shown = short(address, 80)
    if scheme.lower() not in SCHEDULER_SCHEMES:
        raise SceneError(
            f"--scheduler {shown}: the scheme {cut(scheme, 20)}:// is not supported; give tcp://HOST:PORT, "
            "ws://HOST:PORT or HOST:PORT (tls and wss need certificates, ucx the UCX-Py package)"
        )
    host, _, port = rest.rpartition(":")
    if scheme.lower() != "inproc" and (not host or not port.isdigit()):
        raise SceneError(
            f"--scheduler {shown}: expected tcp://HOST:PORT, ws://HOST:PORT or HOST:PORT, e.g. tcp://127.0.0.1:8786"
        )


@contextlib.contextmanager
def study_client(workers: int, scheduler: str | None = None):
    """A dask.distributed Client: connected to ``scheduler``, or to a new LocalCluster of
    ``workers`` workers (closed on exit). An unreachable scheduler is a SceneError (exit 2)."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SceneError(
                f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                f"({str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=False, dashboard_address=None, silence_logs=logging.ERROR
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_tasks(client, run_point, study, points, point_dir_of, priority_of, on_row) -> None:
    """Submit ``run_point(study, point, point_dir_of(point))`` for every point (higher
    ``priority_of`` first) and hand each finished (point, row) to ``on_row`` as it arrives. Ctrl-C
    cancels the points not yet started and is raised again."""
    from distributed import as_completed

    # submitted in priority order too: a worker takes the first task(s) as they arrive, before the
    # later, higher-priority ones reach the scheduler
    ordered = sorted(points, key=priority_of, reverse=True)
    futures = {
        client.submit(run_point, study, point, point_dir_of(point), pure=False, priority=priority_of(point)): point
        for point in ordered
    }
    try:
        for future in as_completed(futures):
            on_row(futures[future], future.result())
    except KeyboardInterrupt:
        client.cancel(list(futures))
        raise
