"""The lab's render worker: one thread, the newest request wins.

:meth:`Worker.submit` queues a job and returns its id at once (the request thread never
renders). The thread runs the newest job only: a job submitted while another runs
supersedes it, and whatever the superseded one finishes is discarded, never published.
The page polls :meth:`Worker.state` for a job's stage and, once it is ``done``, its result.

Where a job runs:

* in the worker's thread (``run``): the running job is told through
  :meth:`JobContext.step`, checked between stages, so it stops at its next stage;
* in a child process (``processes``, what ``renderlab lab`` uses;
  :mod:`renderlab.lab.runner`): its stages, results and history points come back as
  messages, and a superseded job's process is killed at once, wherever it is (inside a
  kernel call, between explain's figures); the newer job starts in the warm spare.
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

    def record_point(self, point: dict) -> None:
        """Add ``point`` to the session's history (``Worker.on_point``), unless superseded."""
        with self.worker._lock:
            if self.superseded:
                raise Superseded()
        if self.worker.on_point is not None:
            self.worker.on_point(point)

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
    processes : dict, optional
        Run each job in a child process instead (:class:`~renderlab.lab.runner.JobProcess`,
        given these ``LabSession`` arguments); ``run`` is then not called.
    on_point : callable, optional
        ``on_point(point)``: a job's history point (:meth:`JobContext.record_point`).
    """

    def __init__(self, run: Callable | None, processes: dict | None = None,
                 on_point: Callable | None = None):
        self.run, self.processes, self.on_point = run, processes, on_point
        self._runners: list = []        # the child processes: at most one running, one spare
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
        for runner in list(self._runners):
            runner.kill()
        self._runners.clear()

    def processes_ready(self) -> int:
        """How many job processes are warm (0 without ``processes``)."""
        return sum(r.check_ready() for r in list(self._runners))

    def _loop(self) -> None:
        while True:
            if self.processes is not None:
                with self._lock:
                    idle = self._pending is None
                try:        # a spare is started only while no job waits: never beside one
                    self._keep_runners(start=idle)
                except Exception:  # noqa: BLE001  (no file descriptors, no memory) retried
                    traceback.print_exc()
                    time.sleep(1.0)
            with self._wake:
                if self._pending is None and not self._stop:
                    # with processes, wake now and then to start the spare once one is warm
                    self._wake.wait(None if self.processes is None else 0.2)
                if self._stop:
                    return
                if self._pending is None:
                    continue
                job_id, job = self._pending
                self._pending = None
                self._states[job_id].update(status="running", stage="starting",
                                            started=time.time())
            ctx = JobContext(self, job_id)
            if self.processes is not None:
                try:
                    self._run_in_process(job, ctx)
                except Exception as exc:  # noqa: BLE001  the page shows it; the loop lives on
                    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
                    self._finish_failed(ctx, [f"internal error: {last}"])
                continue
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

    # ------------------------------------------------------------------ child processes
    def _keep_runners(self, start: bool = True) -> None:
        """Drop dead job processes and, with ``start``, start one so that two are there (one
        to run, one spare); a new one starts only once the others are warm, so that it
        never slows the first down."""
        from renderlab.lab.runner import JobProcess

        for runner in [r for r in self._runners if not r.alive]:
            runner.kill()
            self._runners.remove(runner)
        if start and len(self._runners) < 2 and all(r.check_ready() for r in self._runners):
            self._runners.append(JobProcess(self.processes))

    def _ready_runner(self, ctx: JobContext):
        """A warm job process, waiting for one (None if superseded or stopped meanwhile)."""
        said = False
        while not (ctx.superseded or self._stop):
            ready = [r for r in self._runners if r.check_ready()]
            if ready:
                return ready[0]
            self._keep_runners()            # none warm: one must start (or be waited for)
            for runner in self._runners:
                if runner.check_ready():
                    return runner
                if not runner.alive:
                    raise RenderlabError(f"the lab's job process could not start (exit code "
                                         f"{runner.exitcode}); see the lab's log")
            if not said:
                self._update(ctx.id, stage="waiting for a job process to start")
                said = True
            self._runners[0].check_ready(0.05)
        return None

    def _run_in_process(self, job: dict, ctx: JobContext) -> None:
        try:
            runner = self._ready_runner(ctx)
        except RenderlabError as exc:
            self._finish_failed(ctx, [str(exc)])
            self._keep_runners()
            return
        if runner is None:
            self._update(ctx.id, status="superseded")
            return
        self._update(ctx.id, started=time.time(), stage="starting")
        try:
            runner.conn.send(("job", ctx.id, job))
            while True:
                if ctx.superseded or self._stop:
                    raise Superseded()
                if not runner.conn.poll(0.05):
                    continue
                message = runner.conn.recv()
                kind = message[0]
                if kind == "step":
                    ctx.step(message[1], **message[2])
                elif kind == "publish":
                    ctx.publish(message[1], message[2])
                elif kind == "point":
                    ctx.record_point(message[1])
                elif kind == "failed":
                    self._finish_failed(ctx, message[1])
                    return
                elif kind == "done":
                    with self._lock:
                        state = self._states.get(ctx.id)
                        if state is not None and state["status"] == "running":
                            state["status"] = "superseded" if ctx.superseded else "done"
                    return
        except Superseded:
            runner.kill()           # wherever it is: the spare takes the next job
            self._update(ctx.id, status="superseded")
        except (EOFError, OSError):
            why = self._ended(runner)       # its own exit code first, then our kill
            runner.kill()
            self._finish_failed(ctx, [why])
        except Exception as exc:  # noqa: BLE001  an unexpected message fails the job only
            runner.kill()
            last = traceback.format_exception_only(type(exc), exc)[-1].strip()
            self._finish_failed(ctx, [f"internal error: {last}"])
        finally:
            if not self._stop:
                self._keep_runners(start=False)     # the idle loop starts the spare

    @staticmethod
    def _ended(runner) -> str:
        """Why a job process stopped answering, from its exit code."""
        import subprocess

        try:                # it ended by itself: its own exit code, not our kill's
            code = runner.process.wait(5)
        except subprocess.TimeoutExpired:   # still there (the pipe broke): killed by the caller
            code = None
        return (f"the job's process ended (exit code {code}) before the job was done"
                + ("; out of memory? lower render.samples or the image size"
                   if code == -9 else ""))
