"""The worker side of a batch: ignore the stop signals, die with the batch, start no job
once told to stop.

:func:`start_worker` runs first in every worker process (the local pool's initializer, a
Dask worker's plugin). It ignores SIGINT and SIGTERM (the batch process decides what a
Ctrl-C does, :mod:`renderlab.batch.interrupt`) and ties the worker's life to the batch
process: on Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill it when its
parent dies, and everywhere a watchdog thread kills it within :data:`WATCH_PERIOD`
seconds of its parent pid changing (the parent died and the worker was re-parented). The
parent is checked once right after, in case it died before the worker got this far. So
after ``kill -9`` of the batch nothing it started renders or writes on.

:func:`run_task` is what the local executor submits: :func:`renderlab.batch.jobs.run_job`,
unless the batch's stop event is set, then a ``cancelled`` result that wrote nothing.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

from renderlab.batch.interrupt import STOP_SIGNALS
from renderlab.batch.jobs import run_job

__all__ = ["start_worker", "run_task", "cancelled_result", "WATCH_PERIOD"]

#: Seconds between two looks of the watchdog at the parent's pid.
WATCH_PERIOD = 0.5
_PR_SET_PDEATHSIG = 1
_STOP = _STARTED = None      # a local pool worker's shared stop byte and start marks


def _die() -> None:
    os.kill(os.getpid(), signal.SIGKILL)   # no exit handlers: nothing more is written


def _parent_death_signal() -> None:
    """Linux: the kernel sends SIGKILL when the parent dies (no-op elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass                             # the watchdog still holds


def _watch(parent: int) -> None:
    tick = threading.Event()
    while not tick.wait(WATCH_PERIOD):
        if os.getppid() != parent:
            _die()


def start_worker(parent: int, stop=None, started=None) -> None:
    """Set up a worker process of the batch whose pid is ``parent``.

    Parameters
    ----------
    parent : int
        The batch process's pid (a spawned worker's parent).
    stop : multiprocessing.sharedctypes value, optional
        A shared byte the batch sets to 1 on its first stop signal (in the signal
        handler: a store, no lock): :func:`run_task` then starts nothing.
    started : multiprocessing.sharedctypes array, optional
        One byte per task, set by :func:`run_task` as the job starts: the batch tells a
        job it kills from one that was only queued.
    """
    global _STOP, _STARTED
    _STOP, _STARTED = stop, started
    if threading.current_thread() is threading.main_thread():
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        if hasattr(signal, "pthread_sigmask"):   # blocked by the batch while it spawned us
            signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    _parent_death_signal()
    if os.getppid() != parent:           # died before the death signal was set
        _die()
    threading.Thread(target=_watch, args=(parent,), name="renderlab-parent-watch",
                     daemon=True).start()


def cancelled_result(job) -> dict:
    """The result of a job the stop cancelled before it started: nothing was written."""
    return {"label": job.label, "out": job.out, "status": "cancelled", "seconds": 0.0,
            "error": f"{job.label}: not started (the batch was stopped)",
            "rmse": None, "reference": None}


def run_task(index: int, job, *args) -> dict:
    """:func:`renderlab.batch.jobs.run_job` ``(job, *args)``, unless the batch is stopping;
    task ``index`` is marked started first."""
    if _STOP is not None and _STOP.value:
        return cancelled_result(job)
    if _STARTED is not None:
        _STARTED[index] = 1
    return run_job(job, *args)
