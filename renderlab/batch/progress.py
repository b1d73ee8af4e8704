"""Progress of a batch: a rich display (done, running, failed, skipped, time left) on a
terminal; one plain line per job when the output is not one. Errors go to stderr, each
the one line ``renderlab render`` prints.

When a stop signal comes (:mod:`renderlab.batch.interrupt`) its notice goes to stderr in
one line (:meth:`BatchProgress.notice`), the display shows ``stopping`` and counts the
jobs ``cancelled``, and each job not run or killed gets one stderr line naming it."""

from __future__ import annotations

import sys
import time

__all__ = ["BatchProgress"]


class BatchProgress:
    def __init__(self, total: int, skipped: int, workers: int, stream=None):
        self.total, self.workers = total, max(1, workers)
        self.done = self.failed = self.cancelled = 0
        self.skipped = skipped
        self.stopping = False
        self.t0 = time.perf_counter()
        self.stream = stream or sys.stdout
        self.bar = self.task = None

    @property
    def running(self) -> int:
        return max(0, min(self.workers, self.total - self.skipped - self.done - self.failed
                          - self.cancelled))

    def _fields(self) -> str:
        more = f", cancelled {self.cancelled}" if self.stopping or self.cancelled else ""
        return (f"{'stopping: ' if self.stopping else ''}done {self.done}, running "
                f"{self.running}, failed {self.failed}, skipped {self.skipped}{more}")

    def __enter__(self):
        if getattr(self.stream, "isatty", lambda: False)():
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)

            self.bar = Progress(TextColumn("batch"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[counts]}"), TimeElapsedColumn(),
                                TextColumn("left"), TimeRemainingColumn())
            self.bar.__enter__()
            self.task = self.bar.add_task("batch", total=self.total,
                                          completed=self.skipped, counts=self._fields())
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False

    def line(self, text: str) -> None:
        if self.bar is not None:
            self.bar.console.print(text, markup=False, highlight=False)
        else:
            print(text, file=self.stream, flush=True)

    def notice(self, text: str) -> None:
        """A stop signal's one-line notice, on stderr (above the display on a terminal)."""
        self.stopping = True
        print(text, file=sys.stderr, flush=True)
        if self.bar is not None:
            self.bar.update(self.task, counts=self._fields())

    def skip(self, job) -> None:
        self.line(f"{job.label}: skipped (inputs unchanged, outputs complete) -> {job.out}/")

    def result(self, job, res: dict) -> None:
        if res["status"] == "ok":
            self.done += 1
            extra = f", RMSE {res['rmse']:.4g}" if res.get("rmse") is not None else ""
            ref = f", reference {res['reference']}" if res.get("reference") else ""
            self.line(f"{job.label}: rendered in {res['seconds']:.2f} s{ref}{extra} -> "
                      f"{job.out}/")
        elif res["status"] in ("cancelled", "killed"):
            self.cancelled += 1
            print(f"renderlab: {res['status']}: {res['error']}", file=sys.stderr, flush=True)
            if self.bar is not None:
                self.bar.update(self.task, counts=self._fields())
            return                   # the summary line follows: no progress line each
        else:
            self.failed += 1
            print(f"renderlab: error: {res['error']}", file=sys.stderr, flush=True)
        finished = self.done + self.failed + self.skipped
        if self.bar is not None:
            self.bar.update(self.task, completed=finished, counts=self._fields())
        else:
            left = ""
            ran = self.done + self.failed
            if ran and finished < self.total and not self.stopping:
                per = (time.perf_counter() - self.t0) / ran
                left = f", about {per * (self.total - finished):.0f} s left"
            self.line(f"[{finished}/{self.total}] {self._fields()}{left}")
