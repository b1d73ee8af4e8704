"""The Dask executor: ``dask.distributed``.

No address: a ``LocalCluster`` of ``jobs`` worker processes, one thread each. An address
(``tcp://host:8786``): any running scheduler (``dask scheduler`` here, ``dask worker
tcp://host:8786`` on each machine); the workers need renderlab installed and the scene,
output and reference folders at the same paths (a shared file system). Each task is
:func:`renderlab.batch.jobs.run_job`, as for the local executor.
"""

from __future__ import annotations

from renderlab.batch.jobs import run_job
from renderlab.errors import RenderlabError

__all__ = ["run_dask"]


def run_dask(tasks, jobs: int = 1, root="references", compare: bool = True,
             scheduler: str | None = None, repeat: int | None = None):
    """Run ``tasks`` (``(Job, key)`` pairs) on Dask; yield ``(job, result)`` as each
    finishes."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:      # pragma: no cover - pinned in requirements.lock
        raise RenderlabError(f"--executor dask needs dask.distributed ({exc}); "
                             f"pip install 'dask[distributed]'") from None
    tasks = list(tasks)
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            cluster = LocalCluster(n_workers=max(1, jobs), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   env={"NUMBA_NUM_THREADS": "1"} if jobs > 1 else {})
            client = Client(cluster)
    except OSError as exc:
        raise RenderlabError(f"--scheduler {scheduler}: cannot reach the Dask scheduler "
                             f"({exc}); start one with `dask scheduler`") from None
    threads = 1 if jobs > 1 else None
    try:
        futures = {}
        for job, key in tasks:
            f = client.submit(run_job, job, str(root), key, threads, compare, repeat, pure=False,
                              key=f"renderlab-job-{abs(hash((job.label, key)))}")
            futures[f] = job
        for fut in as_completed(list(futures)):
            job = futures[fut]
            try:
                yield job, fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
                yield job, {"label": job.label, "out": job.out, "status": "failed",
                            "seconds": 0.0, "rmse": None, "reference": None,
                            "error": f"{job.label}: the Dask task failed "
                                     f"({type(exc).__name__}: {exc})"}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
