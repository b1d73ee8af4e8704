"""Stopping a batch when told: the first Ctrl-C (SIGINT) or SIGTERM stops, the second kills.

While a batch runs, :class:`StopSignals` catches SIGINT and SIGTERM in the batch process
instead of letting them raise wherever the main thread happens to be. The first one stops
scheduling: no job starts after it, the queued ones are cancelled, the running ones
finish; one line on stderr says so and that a second one kills them. The second kills the
running workers at once; a killed job has no ``job.json`` (it is written last), so it is
never taken as done and the next run redoes it. The executors poll :meth:`StopSignals.poll`
between results; when they return, :func:`renderlab.batch.run_batch` raises
:class:`BatchInterrupted` carrying the summary (the jobs not run marked ``cancelled``, the
killed ones ``killed``), and ``renderlab batch`` prints it and exits ``128 + signal``
(130 for Ctrl-C, 143 for SIGTERM).

The workers ignore SIGINT and SIGTERM (:mod:`renderlab.batch.worker`): a Ctrl-C at a
terminal reaches the whole process group, and the batch process decides.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading

__all__ = ["StopSignals", "NoStop", "BatchInterrupted", "STOP_SIGNALS",
           "blocked_stop_signals"]

#: The signals that stop a batch (and that its workers ignore).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_NAMES = {signal.SIGINT: "Ctrl-C", signal.SIGTERM: "SIGTERM"}


class BatchInterrupted(KeyboardInterrupt):
    """A batch stopped by a signal; ``summary`` says what was done and what was not.

    A :class:`KeyboardInterrupt`, so a caller that does not look for it stops as on any
    Ctrl-C.

    Attributes
    ----------
    summary : dict
        :func:`renderlab.batch.run_batch`'s summary, ``interrupted`` true.
    signum : int
        The first signal received.
    """

    def __init__(self, summary: dict, signum: int):
        super().__init__(f"batch interrupted by {_NAMES.get(signum, signum)}")
        self.summary, self.signum = summary, signum


class StopSignals:
    """Count SIGINT and SIGTERM while the block runs (main thread only; elsewhere inert).

    Parameters
    ----------
    say : callable, optional
        Called with each one-line notice (the first signal's, the second's); default a
        line on stderr.
    """

    def __init__(self, say=None):
        self.count = 0
        self.signum: int | None = None
        self._said = 0
        self._say = say or (lambda text: print(text, file=sys.stderr, flush=True))
        self._old: dict = {}
        self._hooks: list = []

    def on_first(self, hook) -> None:
        """Call ``hook()`` inside the handler of the first signal (and now, if it came):
        for a store into shared memory that the workers read, nothing that takes a lock."""
        self._hooks.append(hook)
        if self.count:
            hook()

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in STOP_SIGNALS:
                self._old[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc):
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old.clear()
        return False

    def _handle(self, signum, frame):
        # Only counting here: the handler runs between two bytecodes of whatever the main
        # thread is doing (perhaps inside a lock of the executor); the executors act on it.
        self.count += 1
        if self.signum is None:
            self.signum = signum
            for hook in self._hooks:
                hook()

    @property
    def stopping(self) -> bool:
        """A first signal came: start nothing more."""
        return self.count >= 1

    @property
    def killing(self) -> bool:
        """A second signal came: kill the running jobs."""
        return self.count >= 2

    def poll(self) -> int:
        """0 (go on), 1 (stop scheduling) or 2 (kill the running jobs); says each new
        state once."""
        state = min(self.count, 2)
        if state >= 1 and self._said < 1:
            name = _NAMES.get(self.signum, f"signal {self.signum}")
            again = "Ctrl-C again" if self.signum == signal.SIGINT else "a second signal"
            self._say(f"renderlab: {name}: stopping: no more jobs start, the queued ones "
                      f"are cancelled and the running ones finish; {again} kills them")
        if state >= 2 and self._said < 2:
            self._say("renderlab: second signal: killing the running jobs (their outputs "
                      "are not kept as done)")
        self._said = max(self._said, state)
        return state


@contextlib.contextmanager
def blocked_stop_signals():
    """Block SIGINT and SIGTERM in this thread for the block (processes and threads
    started in it inherit the block, the workers until their initializer ignores the
    signals; a signal sent meanwhile reaches this process when the block ends)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class NoStop:
    """A :class:`StopSignals` stand-in that never stops (a caller without one)."""

    count = 0
    stopping = killing = False

    def on_first(self, hook) -> None:
        pass

    def poll(self) -> int:
        return 0
