"""The lab's render worker: one thread, the newest request wins.

:meth:`Worker.submit` queues a job and returns its id at once (the request thread never
renders). The thread runs the newest job only: a job submitted while another runs
supersedes it; the running one is told through :meth:`JobContext.step` (checked between
stages) and whatever it finishes is discarded, never published. The page polls
:meth:`Worker.state` for a job's stage and, once it is ``done``, its result.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections import OrderedDict
from typing import Callable

from renderlab.errors import RenderlabError

__all__ = ["Worker", "JobContext", "Superseded"]

_KEPT_STATES = 64


class Superseded(Exception):
    """Raised by :meth:`JobContext.step` inside a job that a newer one replaced."""


class JobContext:
    """What a running job sees: its id, and :meth:`step` to report progress."""

    def __init__(self, worker: "Worker", job_id: int):
        self.worker, self.id = worker, job_id

    @property
    def superseded(self) -> bool:
        return self.worker.newest != self.id

    def step(self, stage: str, **info) -> None:
        """Record ``stage`` (``"rendering"``, ``"reference"``, ...); raise
        :class:`Superseded` if a newer job was submitted meanwhile."""
        if self.superseded:
            raise Superseded()
        self.worker._update(self.id, stage=stage, **info)

    def publish(self, result: dict, final: bool = False) -> None:
        """Show ``result`` (merged into what was shown); with ``final`` the job is done.
        Never for a superseded job: its result is discarded."""
        with self.worker._lock:
            if self.superseded:
                raise Superseded()
            state = self.worker._states[self.id]
            state["result"] = {**(state.get("result") or {}), **result}
            if final:
                state["status"] = "done"
            state["revision"] += 1


class Worker:
    """A background thread running ``run(job, context)`` for the newest submitted job.

    Parameters
    ----------
    run : callable
        ``run(job: dict, context: JobContext) -> None``; it publishes through
        ``context.publish`` and may raise RenderlabError (shown as the job's error).
    """

    def __init__(self, run: Callable):
        self.run = run
        self.newest = 0
        self._next = 0
        self._pending: tuple[int, dict] | None = None
        self._states: OrderedDict[int, dict] = OrderedDict()
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._stop = False
        self._thread = threading.Thread(target=self._loop, name="renderlab-lab-worker",
                                        daemon=True)
        self._thread.start()

    def submit(self, job: dict) -> int:
        """Queue ``job``; a job still queued or running is superseded. Returns the id."""
        with self._wake:
            self._next += 1
            job_id = self._next
            if self._pending is not None:
                self._states[self._pending[0]].update(status="superseded", stage=None)
            for state in self._states.values():
                if state["status"] in ("queued", "running"):
                    state.update(status="superseded")
            self.newest = job_id
            self._pending = (job_id, job)
            self._states[job_id] = {"id": job_id, "status": "queued", "stage": "queued",
                                    "submitted": time.time(), "result": None, "error": None,
                                    "revision": 0, "kind": job.get("kind", "render")}
            while len(self._states) > _KEPT_STATES:
                self._states.popitem(last=False)
            self._wake.notify()
        return job_id

    def state(self, job_id: int) -> dict | None:
        """A copy of the job's state: ``status`` (queued, running, done, failed,
        superseded), ``stage``, ``seconds``, ``result`` (None unless published), ``error``."""
        with self._lock:
            state = self._states.get(job_id)
            if state is None:
                return None
            out = dict(state)
            out["seconds"] = time.time() - state.get("started", state["submitted"])
            if out["status"] == "superseded":
                out["result"] = None
            return out

    def _update(self, job_id: int, **info) -> None:
        with self._lock:
            if job_id in self._states:
                self._states[job_id].update(info)

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """True once nothing is queued or running (for tests and shutdown)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                busy = self._pending is not None or any(
                    s["status"] in ("queued", "running") for s in self._states.values())
            if not busy:
                return True
            time.sleep(0.02)
        return False

    def stop(self) -> None:
        with self._wake:
            self._stop = True
            self._wake.notify()
        self._thread.join(timeout=5)

    def _loop(self) -> None:
        while True:
            with self._wake:
                while self._pending is None and not self._stop:
                    self._wake.wait()
                if self._stop:
                    return
                job_id, job = self._pending
                self._pending = None
                self._states[job_id].update(status="running", stage="starting",
                                            started=time.time())
            ctx = JobContext(self, job_id)
            try:
                self.run(job, ctx)
                with self._lock:
                    state = self._states.get(job_id)
                    if state is not None and state["status"] == "running":
                        state["status"] = "superseded" if ctx.superseded else "done"
            except Superseded:
                self._update(job_id, status="superseded")
            except RenderlabError as exc:
                self._finish_failed(ctx, str(exc).splitlines())
            except Exception as exc:  # noqa: BLE001  the page shows it; the thread lives on
                last = traceback.format_exception_only(type(exc), exc)[-1].strip()
                self._finish_failed(ctx, [f"internal error: {last}"])

    def _finish_failed(self, ctx: JobContext, lines: list) -> None:
        with self._lock:
            state = self._states.get(ctx.id)
            if state is not None:
                state["status"] = "superseded" if ctx.superseded else "failed"
                state["error"] = None if ctx.superseded else lines
