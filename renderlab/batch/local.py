"""The local executor: worker processes on this machine.

``concurrent.futures.ProcessPoolExecutor`` with the ``spawn`` context (numba's threads and
``fork`` do not mix). With more than one job each worker sets ``NUMBA_NUM_THREADS=1``
before numba loads, so N jobs use N cores rather than N x cores threads.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp

from renderlab.batch.jobs import run_job

__all__ = ["run_local"]


def run_local(tasks, jobs: int = 1, root="references", compare: bool = True,
              repeat: int | None = None):
    """Run ``tasks`` (``(Job, key)`` pairs); yield ``(job, result)`` as each finishes.

    A worker that dies (killed, out of memory) fails the jobs it took down with one line;
    the pool is then started again for the jobs not yet run.
    """
    pending = list(tasks)
    threads = 1 if jobs > 1 else None
    while pending:
        with cf.ProcessPoolExecutor(max_workers=max(1, jobs),
                                    mp_context=mp.get_context("spawn")) as pool:
            futures = {pool.submit(run_job, job, root, key, threads, compare, repeat): (job, key)
                       for job, key in pending}
            pending = []
            broken = False
            for fut in cf.as_completed(futures):
                job, key = futures[fut]
                try:
                    yield job, fut.result()
                except cf.process.BrokenProcessPool:
                    if not broken:      # the first one is the job whose worker died
                        broken = True
                        yield job, _died(job)
                    else:
                        pending.append((job, key))


def _died(job) -> dict:
    return {"label": job.label, "out": job.out, "status": "failed", "seconds": 0.0,
            "error": f"{job.label}: the worker process died (killed or out of memory); "
                     f"nothing of this job was kept", "rmse": None, "reference": None}
