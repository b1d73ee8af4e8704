"""``renderlab batch``: many scenes, folders and sweeps as independent, idempotent jobs.

Each job renders, makes its Mitsuba reference when missing and compares
(:func:`renderlab.batch.jobs.run_job`); a job whose inputs are unchanged and whose
outputs are complete is skipped. ``executor="local"`` runs worker processes on this
machine, ``"dask"`` a ``dask.distributed`` cluster (a ``LocalCluster``, or the running
scheduler at ``scheduler``)::

    from renderlab.batch import run_batch
    summary = run_batch(["configs/"], ["image.width=160"], out="out/batch", jobs=2)

A batch stops when told (:mod:`renderlab.batch.interrupt`): the first Ctrl-C (SIGINT) or
SIGTERM starts no more jobs, cancels the queued ones and lets the running ones finish; a
second kills them. :func:`run_batch` then raises :class:`BatchInterrupted` (a
``KeyboardInterrupt``) whose ``summary`` marks the jobs not run ``cancelled`` and the
killed ones ``killed``. Every worker dies with the batch process
(:mod:`renderlab.batch.worker`), so after ``kill -9`` of the batch nothing writes on.
"""

from __future__ import annotations

import time
from pathlib import Path

from renderlab.batch.interrupt import BatchInterrupted, StopSignals
from renderlab.batch.jobs import JOB_FILE, Job, expand_jobs, job_key, job_state, run_job
from renderlab.errors import RenderlabError

__all__ = ["run_batch", "Job", "expand_jobs", "job_key", "job_state", "run_job",
           "JOB_FILE", "EXECUTORS", "BatchInterrupted"]

EXECUTORS = ("local", "dask")


def run_batch(paths, choices=(), out="out", *, jobs: int = 1, executor: str = "local",
              scheduler: str | None = None, root="references", compare: bool = True,
              progress=None, repeat: int | None = None) -> dict:
    """Run every job of ``paths``; return the summary.

    Parameters
    ----------
    paths : iterable of str or Path
        Scene files, mesh files, folders of scenes, sweeps.
    choices : iterable of str
        Overrides and sweep choices for every scene.
    out : str or Path
        ``OUT/<name>/`` per plain scene, ``OUT/<name>/<point-id>/`` per sweep point.
    jobs : int
        Worker processes (local) or LocalCluster workers (dask).
    executor : "local" or "dask"
    scheduler : str, optional
        A running Dask scheduler's address (dask only).
    root : str or Path
        The shared reference cache.
    compare : bool
        Make references and compare (default).
    progress : BatchProgress-like, optional
        ``skip(job)`` and ``result(job, res)`` callbacks; ``notice(text)``, when it has
        one, prints the stop signals' one-line notices (default: stderr).
    repeat : int, optional
        Timed renders per job after an untimed first one (:mod:`renderlab.timing`; default
        :data:`renderlab.timing.DEFAULT_REPEAT`, 0: render once). A job done with another
        count is run again.

    Returns
    -------
    dict
        ``jobs`` (each: label, out, status ``ok`` / ``skipped`` / ``failed``, error,
        seconds), ``done``, ``skipped``, ``failed`` (labels), ``cancelled`` and ``killed``
        (labels; empty unless interrupted), ``interrupted``, ``seconds``,
        ``check_seconds`` (the time to decide what to skip).

    Raises
    ------
    BatchInterrupted
        SIGINT or SIGTERM stopped the batch (in the main thread only: elsewhere the
        signals are left alone); its ``summary`` is the dict above, with the jobs not
        run ``cancelled`` (never started: nothing written) and those killed by a second
        signal ``killed`` (no ``job.json``: redone next time).
    RenderlabError
        A bad executor or scheduler choice; ``out`` held by another batch or sweep
        (:class:`renderlab.io.folder_lock.FolderInUse`: one line naming the folder and its
        holder's pid).
    """
    if executor not in EXECUTORS:
        raise RenderlabError(f"--executor {executor}: expected one of {', '.join(EXECUTORS)}")
    if scheduler and executor != "dask":
        raise RenderlabError("--scheduler is the Dask scheduler's address: use it with "
                             "--executor dask")
    if scheduler:
        from renderlab.batch.dask import check_address

        check_address(scheduler)               # its form, before anything is written
    from renderlab.io.folder_lock import hold_folder

    with hold_folder(out), StopSignals(getattr(progress, "notice", None)) as stop:
        summary = _run(paths, choices, out, jobs, executor, scheduler, root, compare,
                       progress, repeat, stop)
    if summary["interrupted"]:
        raise BatchInterrupted(summary, stop.signum)
    return summary


def _run(paths, choices, out, jobs, executor, scheduler, root, compare, progress,
         repeat, stop) -> dict:
    """:func:`run_batch`'s work, with ``out`` held; ``stop`` stops it."""
    t0 = time.perf_counter()
    all_jobs = expand_jobs(paths, choices, out)
    seen: dict = {}
    for j in all_jobs:
        if j.out in seen:
            raise RenderlabError(f"{j.out}/: output folder of both {seen[j.out]} and "
                                 f"{j.label}; give them distinct names")
        seen[j.out] = j.label
    results: dict = {}
    tasks = []
    for j in all_jobs:
        if stop.poll():
            break
        state, key = job_state(j, repeat, compare)
        if state == "skip":
            results[j] = {"label": j.label, "out": j.out, "status": "skipped",
                          "error": None, "seconds": 0.0}
        else:
            tasks.append((j, key))
    check = time.perf_counter() - t0
    return_summary = _summary
    if progress is None:
        progress = _Quiet()
    else:
        progress.total, progress.skipped = len(all_jobs), len(results)
    for j in all_jobs:
        if j in results:
            progress.skip(j)
    failed_early = [(j, k) for j, k in tasks if j.error]
    for j, _ in failed_early:
        res = run_job(j)
        results[j] = res
        progress.result(j, res)
    tasks = [(j, k) for j, k in tasks if not j.error]
    if tasks and not stop.poll():
        if executor == "local":
            from renderlab.batch.local import run_local
            stream = run_local(tasks, jobs, root, compare, repeat, stop)
        else:
            from renderlab.batch.dask import run_dask
            stream = run_dask(tasks, jobs, root, compare, scheduler, repeat, stop)
        for j, res in stream:
            results[j] = res
            progress.result(j, res)
    if stop.poll():
        from renderlab.batch.worker import cancelled_result

        for j in all_jobs:
            if j not in results:
                results[j] = cancelled_result(j)
                progress.result(j, results[j])
    return return_summary(all_jobs, results, t0, check, executor, jobs, out,
                          bool(stop.stopping))


def _summary(all_jobs, results, t0, check, executor, jobs, out, interrupted=False) -> dict:
    entries = [dict(results[j], point_id=j.point_id, scene=j.scene) for j in all_jobs]

    def labels(status):
        return [e["label"] for e in entries if e["status"] == status]

    return {"jobs": entries, "total": len(entries),
            "done": sum(e["status"] == "ok" for e in entries),
            "skipped": sum(e["status"] == "skipped" for e in entries),
            "failed": labels("failed"), "cancelled": labels("cancelled"),
            "killed": labels("killed"), "interrupted": interrupted,
            "executor": executor, "workers": jobs, "out": str(Path(out)),
            "check_seconds": round(check, 6),
            "seconds": round(time.perf_counter() - t0, 6)}


class _Quiet:
    total = skipped = 0

    def skip(self, job):
        pass

    def result(self, job, res):
        pass
