"""The local executor: worker processes on this machine.

``concurrent.futures.ProcessPoolExecutor`` with the ``spawn`` context (numba's threads and
``fork`` do not mix). With more than one job each worker sets ``NUMBA_NUM_THREADS=1``
before numba loads, so N jobs use N cores rather than N x cores threads.

Each worker starts with :func:`renderlab.batch.worker.start_worker`: it ignores SIGINT and
SIGTERM and dies with the batch process. On the batch's first stop signal
(:class:`renderlab.batch.interrupt.StopSignals`) a shared byte, set in the signal handler
itself, tells the workers to start nothing more (a job already handed to a worker's queue
returns ``cancelled`` unrun); the running jobs finish. On the second the workers are
killed, the jobs they had started reported ``killed``, and the temporaries they were
writing removed.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
from pathlib import Path

from renderlab.batch.interrupt import NoStop, blocked_stop_signals
from renderlab.batch.worker import run_task, start_worker

__all__ = ["run_local", "POLL_PERIOD"]

#: Seconds between two looks at the stop signals while jobs run.
POLL_PERIOD = 0.1


def run_local(tasks, jobs: int = 1, root="references", compare: bool = True,
              repeat: int | None = None, stop=None):
    """Run ``tasks`` (``(Job, key)`` pairs); yield ``(job, result)`` as each finishes.

    A worker that dies (killed, out of memory) fails the jobs it took down with one line;
    the pool is then started again for the jobs not yet run. ``stop`` (a
    :class:`renderlab.batch.interrupt.StopSignals`) stops it: the jobs cancelled are not
    yielded, the killed ones are, with status ``killed``.
    """
    stop = stop or NoStop()
    ctx = mp.get_context("spawn")
    pending = list(tasks)
    threads = 1 if jobs > 1 else None
    while pending and not stop.poll():
        halt = ctx.RawValue("b", 0)      # lock-free: the signal handler sets it
        stop.on_first(lambda flag=halt: setattr(flag, "value", 1))
        started = ctx.RawArray("b", len(pending))
        known = set(mp.active_children())
        pool = cf.ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx,
                                      initializer=start_worker,
                                      initargs=(os.getpid(), halt, started))
        try:
            with blocked_stop_signals():     # the workers start with the signals blocked
                futures = {pool.submit(run_task, i, job, root, key, threads, compare,
                                       repeat): (i, job, key)
                           for i, (job, key) in enumerate(pending)}
            workers = [p for p in mp.active_children() if p not in known]
            pending = []
            yield from _collect(futures, pending, workers, stop, started)
        finally:
            halt.value = 1                  # a closed generator starts nothing more
            pool.shutdown(wait=True, cancel_futures=not stop.killing)


def _collect(futures, pending, workers, stop, started):
    """Yield the results of ``futures`` as they come; act on ``stop`` in between."""
    broken = False
    waiting = set(futures)
    while waiting:
        done, waiting = cf.wait(waiting, timeout=POLL_PERIOD,
                                return_when=cf.FIRST_COMPLETED)
        stop.poll()                        # its notice before the jobs it cancelled
        for fut in done:
            if fut.cancelled():
                continue
            _, job, key = futures[fut]
            try:
                yield job, fut.result()
            except cf.process.BrokenProcessPool:
                if stop.killing:
                    continue               # killed by the stop: said below
                if not broken:             # the first one is the job whose worker died
                    broken = True
                    yield job, _died(job)
                elif not stop.stopping:    # stopping: left out, so reported cancelled
                    pending.append((job, key))
        # On the first signal the queued jobs are not cancelled here: the stop byte has
        # the workers return them unrun, and a cancelled future in a pool broken by the
        # second signal makes Python 3.11's pool thread print a traceback.
        if stop.poll() >= 2:
            for p in workers:
                p.kill()
            for p in workers:
                p.join(10)
            cf.wait(waiting, timeout=10)   # the pool marks them broken
            for fut in waiting:
                i, job, _ = futures[fut]
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    yield job, fut.result()    # finished just before the kill
                elif started[i]:
                    _remove_temporaries(job)
                    yield job, killed_result(job)
            return                             # the others: cancelled, never started


def _remove_temporaries(job) -> None:
    from renderlab.batch.jobs import _remove_stale_temporaries

    _remove_stale_temporaries(Path(job.out))


def killed_result(job) -> dict:
    """The result of a job killed by the second stop signal: no ``job.json``, unless the
    job wrote it (its last file) just before the kill, when the next run skips it."""
    from renderlab.batch.jobs import JOB_FILE

    then = ("it had just written its job.json, so the next run skips it"
            if (Path(job.out) / JOB_FILE).is_file()
            else "it has no job.json, so the next run redoes it")
    return {"label": job.label, "out": job.out, "status": "killed", "seconds": 0.0,
            "error": f"{job.label}: killed by the second signal; {then}", "rmse": None,
            "reference": None}


def _died(job) -> dict:
    return {"label": job.label, "out": job.out, "status": "failed", "seconds": 0.0,
            "error": f"{job.label}: the worker process died (killed or out of memory); "
                     f"nothing of this job was kept", "rmse": None, "reference": None}
