"""The lab's job processes: a job runs in a child process, killed when a newer job comes.

One render call at the largest size the lab allows (8192 x 8192) spends over 15 s in a
single compiled kernel, which no flag can interrupt; a child process can be stopped at
once. :class:`JobProcess` is one such child: it imports renderlab, draws the explain
figures of a tiny scene so the kernels and libraries are loaded, says it is ready, then
runs the jobs it is sent one after another, reporting each stage, result and history
point back through its pipe. The worker
(:mod:`renderlab.lab.worker`) keeps one spare warm beside the running one, so the job that
supersedes a running one starts in the spare at once while a new spare warms up.

A child dies with the lab: it is killed on stop, and on Linux the kernel kills it when its
parent dies (``PR_SET_PDEATHSIG``); it ignores Ctrl-C, which the lab handles.
"""

from __future__ import annotations

import threading
import traceback

__all__ = ["JobProcess", "ChildContext"]


class ChildContext:
    """The :class:`~renderlab.lab.worker.JobContext` of a job in a child: every call is a
    message to the lab, which decides (a superseded job's process is killed there)."""

    superseded = False

    def __init__(self, conn, job_id: int):
        self.conn, self.id = conn, job_id

    def step(self, stage: str, **info) -> None:
        self.conn.send(("step", stage, info))

    def publish(self, result: dict, final: bool = False) -> None:
        self.conn.send(("publish", result, final))

    def record_point(self, point: dict) -> None:
        self.conn.send(("point", point))


def _die_with_parent() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):    # not Linux: killed by the lab's stop only
        pass


def _warm() -> None:
    """Load what a first job needs: the kernels of a tiny render and, when the figures are
    there, explain's (its renders, matplotlib and its fonts)."""
    import tempfile

    import renderlab
    from renderlab._tiny_scene import tiny_scene
    from renderlab.config.loader import scene_from_dict
    from renderlab.lab.session import explain_api

    scene = scene_from_dict(tiny_scene())
    explain = explain_api()
    if explain is None:
        renderlab.render(scene)
        return
    with tempfile.TemporaryDirectory(prefix="renderlab-lab-warm-") as folder:
        explain(scene, folder, reference=False)


def _child_main(fd: int) -> None:
    """The child: ``python -m renderlab.lab.runner FD``, its pipe to the lab on ``FD``."""
    import os
    from multiprocessing.connection import Connection

    from renderlab.errors import RenderlabError
    from renderlab.lab.session import LabSession

    _die_with_parent()
    conn = Connection(fd)
    parent, session_args = conn.recv()
    if os.getppid() != parent:          # the lab is gone already
        return
    session = LabSession(**session_args, worker=None)
    try:
        _warm()
    except Exception:  # noqa: BLE001  a job will say what is wrong, in its own words
        pass
    try:
        conn.send(("ready",))
        while True:
            try:
                _, job_id, job = conn.recv()
            except (EOFError, OSError):
                return
            ctx = ChildContext(conn, job_id)
            try:
                session.run_job(job, ctx)
                conn.send(("done",))
            except RenderlabError as exc:
                conn.send(("failed", str(exc).splitlines()))
            except (BrokenPipeError, ConnectionError):
                raise
            except Exception as exc:  # noqa: BLE001  the page shows it; the process lives on
                last = traceback.format_exception_only(type(exc), exc)[-1].strip()
                conn.send(("failed", [f"internal error: {last}"]))
    except (BrokenPipeError, ConnectionError):      # the lab is gone: so is this process
        return


class JobProcess:
    """One warm child process running lab jobs (see the module's docstring).

    The child is ``python -m renderlab.lab.runner`` in a process group of its own, so a
    Ctrl-C in the lab's terminal reaches the lab only (which then stops its children); its
    warnings and errors go to the lab's stderr.

    Parameters
    ----------
    session_args : dict
        ``LabSession``'s arguments (``roots``, ``out``, ``base_overrides``,
        ``reference_roots``, ``tag``), rebuilt in the child.
    """

    def __init__(self, session_args: dict):
        import os
        import socket
        import subprocess
        import sys
        from multiprocessing.connection import Connection

        ours, theirs = socket.socketpair()
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "renderlab.lab.runner", str(theirs.fileno())],
                pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, process_group=0)   # it speaks through the pipe
        except BaseException:
            ours.close()
            raise
        finally:
            theirs.close()
        self.conn = Connection(ours.detach())
        try:
            self.conn.send((os.getpid(), session_args))
        except BaseException:       # the child went at once: nothing of it is kept
            self.process.kill()
            self.process.wait()
            self.conn.close()
            raise
        self.ready = False
        self._asking = threading.Lock()   # the page's requests ask too, from other threads

    def check_ready(self, timeout: float = 0.0) -> bool:
        """True once the child said it is ready (waits up to ``timeout`` seconds)."""
        with self._asking:
            try:
                if not self.ready and self.conn.poll(timeout):
                    self.ready = self.conn.recv() == ("ready",)
            except (EOFError, OSError):      # it died, or was killed and closed
                return False
        return self.ready

    @property
    def alive(self) -> bool:
        return self.process.poll() is None

    @property
    def exitcode(self):
        """The child's exit code (negative: the signal that ended it), None while alive."""
        return self.process.poll()

    def kill(self) -> None:
        """Stop the child now (SIGKILL) and reap it."""
        import subprocess

        if self.process.poll() is None:
            self.process.kill()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:   # stuck in the kernel: reaped when it leaves
            pass
        self.conn.close()


if __name__ == "__main__":
    import sys

    _child_main(int(sys.argv[1]))
