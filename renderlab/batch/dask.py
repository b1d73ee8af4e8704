"""The Dask executor: ``dask.distributed``.

No address: a ``LocalCluster`` of ``jobs`` worker processes, one thread each. An address
(``tcp://host:8786``, checked first: :func:`probe_scheduler`): any running scheduler
(``dask scheduler`` here, ``dask worker tcp://host:8786`` on each machine); the workers
need renderlab installed and the scene, output and reference folders at the same paths (a
shared file system). Each task is
:func:`renderlab.batch.jobs.run_job`, as for the local executor.

Stopping (:mod:`renderlab.batch.interrupt`): on the first signal a Dask ``Event`` tells
every task not yet started to return ``cancelled`` unrun; the running ones finish. (The
event is set from the batch's poll, up to ``POLL_PERIOD`` after the signal, not from the
signal handler as the local executor's stop byte is: a job a worker takes in that gap
runs.) On the second the unfinished futures are cancelled; a LocalCluster's worker
processes are killed and the cluster closed, while on a running scheduler (whose workers
are not ours to kill) a second ``Event`` has each running job stop before its next write,
without a ``job.json``. A LocalCluster's workers load :mod:`renderlab.batch.dask_worker` first
(distributed's worker ``preload``): they ignore SIGINT and SIGTERM and die with the
batch process.
"""

from __future__ import annotations

import os
import socket
import time
import uuid
from pathlib import Path

from renderlab.batch.interrupt import NoStop
from renderlab.batch.jobs import run_job
from renderlab.errors import RenderlabError

__all__ = ["run_dask", "check_address", "probe_scheduler", "CONNECT_TIMEOUT",
           "GREETING_TIMEOUT"]

#: Seconds to wait for the scheduler's TCP connection and for the client's handshake.
CONNECT_TIMEOUT = 20.0
#: A Dask scheduler writes its handshake as soon as it accepts a connection: a server
#: that stays silent this long (seconds) is something else (an HTTP server waits for a
#: request, and Dask's client would wait for it without end).
GREETING_TIMEOUT = 5.0
_EXPECTED = "expected tcp://host:port, e.g. tcp://127.0.0.1:8786 (`dask scheduler` prints it)"
_OTHER_SCHEMES = {
    "tls": "TLS needs certificates and a security configuration renderlab does not set",
    "inproc": "an inproc:// address lives inside one process; a batch needs a scheduler "
              "other processes can reach",
    "ucx": "UCX needs the ucx-py transport, not installed",
    "ws": "a websocket address needs distributed's websocket transport",
    "wss": "a websocket address needs distributed's websocket transport",
}


def check_address(address: str) -> tuple[str, int]:
    """``(host, port)`` of a scheduler address, or a one-line :class:`RenderlabError`.

    Parameters
    ----------
    address : str
        ``tcp://host:port`` (``host:port`` is read as tcp).
    """
    text = str(address).strip()
    where = f"--scheduler {address}"
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    scheme = scheme.lower()
    if scheme in _OTHER_SCHEMES:
        raise RenderlabError(f"{where}: {_OTHER_SCHEMES[scheme]}; {_EXPECTED}")
    if scheme != "tcp":
        raise RenderlabError(f"{where}: unknown protocol {scheme}://; {_EXPECTED}")
    if rest.startswith("["):                          # [IPv6]:port
        host, _, port = rest[1:].partition("]")
        port = port[1:] if port.startswith(":") else ""
    else:
        host, _, port = rest.rpartition(":")
    if not host or not port or "/" in rest or " " in rest:
        raise RenderlabError(f"{where}: not an address (no host and port); {_EXPECTED}")
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise RenderlabError(f"{where}: port {port!r} is not a number from 1 to 65535; "
                             f"{_EXPECTED}")
    return host, int(port)


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT,
                    greeting: float = GREETING_TIMEOUT) -> str:
    """Check that a Dask scheduler answers at ``address``; its ``tcp://host:port``.

    Connects (at most ``timeout`` seconds) and waits at most ``greeting`` seconds for the
    first bytes a scheduler sends unasked.

    Raises
    ------
    RenderlabError
        One line: the address is malformed, the host unknown, nothing listens, the
        connection timed out, or the server there is not a Dask scheduler.
    """
    host, port = check_address(address)
    where = f"--scheduler {address}"
    try:
        conn = socket.create_connection((host, port), timeout=timeout)
    except socket.gaierror as exc:
        raise RenderlabError(f"{where}: unknown host {host!r} ({exc.strerror or exc}); "
                             f"{_EXPECTED}") from None
    except TimeoutError:
        raise RenderlabError(f"{where}: no answer within {timeout:g} s (a firewall, or no "
                             f"such machine); start one with `dask scheduler`") from None
    except OSError as exc:
        raise RenderlabError(f"{where}: cannot reach the Dask scheduler "
                             f"({exc.strerror or exc}); start one with `dask scheduler`"
                             ) from None
    try:
        conn.settimeout(greeting)
        try:
            first = conn.recv(8)
        except TimeoutError:
            raise RenderlabError(f"{where}: something listens there but said nothing in "
                                 f"{greeting:g} s: not a Dask scheduler (one greets at "
                                 f"once); {_EXPECTED}") from None
        except OSError as exc:
            raise RenderlabError(f"{where}: the connection failed "
                                 f"({exc.strerror or exc}); {_EXPECTED}") from None
    finally:
        conn.close()
    if not first:
        raise RenderlabError(f"{where}: the server closed the connection at once: not a "
                             f"Dask scheduler; {_EXPECTED}")
    if first[:4] in (b"HTTP", b"SSH-", b"220 ", b"+OK "):
        raise RenderlabError(f"{where}: a {first[:4].decode(errors='replace').strip()} "
                             f"server answered, not a Dask scheduler; {_EXPECTED}")
    return f"tcp://{host}:{port}" if ":" not in host else f"tcp://[{host}]:{port}"


def _dask_task(job, root, key, threads, compare, repeat, names):
    """One job on a Dask worker: ``cancelled`` unrun once the stop event is set, else its
    start event set and the job run, stopping before its next write once the kill event
    is set (``names``: the three events' names)."""
    from distributed import Event

    stop_name, started_name, kill_name = names
    if Event(stop_name).is_set():
        from renderlab.batch.worker import cancelled_result

        return cancelled_result(job)
    Event(started_name).set()
    kill = Event(kill_name)
    return run_job(job, root, key, threads, compare, repeat, abandon=kill.is_set)


def run_dask(tasks, jobs: int = 1, root="references", compare: bool = True,
             scheduler: str | None = None, repeat: int | None = None, stop=None):
    """Run ``tasks`` (``(Job, key)`` pairs) on Dask; yield ``(job, result)`` as each
    finishes. ``stop`` (a :class:`renderlab.batch.interrupt.StopSignals`) stops it: the
    jobs cancelled are not yielded, the killed ones are, with status ``killed``."""
    try:
        from distributed import Client, Event, LocalCluster
    except ImportError as exc:      # pragma: no cover - pinned in requirements.lock
        raise RenderlabError(f"--executor dask needs dask.distributed ({exc}); "
                             f"pip install 'dask[distributed]'") from None
    from renderlab.batch.local import POLL_PERIOD

    stop = stop or NoStop()
    tasks = list(tasks)
    cluster = None
    if scheduler:
        scheduler_address = probe_scheduler(scheduler)
    try:
        if scheduler:
            client = Client(scheduler_address, timeout=f"{CONNECT_TIMEOUT:g}s")
        else:
            from renderlab.batch.dask_worker import PARENT_VARIABLE

            env = {PARENT_VARIABLE: str(os.getpid())}
            if jobs > 1:
                env["NUMBA_NUM_THREADS"] = "1"
            cluster = LocalCluster(n_workers=max(1, jobs), threads_per_worker=1,
                                   processes=True, dashboard_address=None, env=env,
                                   preload=["renderlab.batch.dask_worker"])
            client = Client(cluster)
    except (OSError, ValueError, TypeError) as exc:   # OSError includes TimeoutError
        raise RenderlabError(f"--scheduler {scheduler}: cannot reach the Dask scheduler "
                             f"({type(exc).__name__}: {exc}); start one with "
                             f"`dask scheduler`") from None
    threads = 1 if jobs > 1 else None
    token = uuid.uuid4().hex
    stop_name, kill_name = f"renderlab-stop-{token}", f"renderlab-kill-{token}"
    try:
        futures, started = {}, {}
        for i, (job, key) in enumerate(tasks):
            started_name = f"renderlab-started-{token}-{i}"
            f = client.submit(_dask_task, job, str(root), key, threads, compare, repeat,
                              (stop_name, started_name, kill_name), pure=False,
                              key=f"renderlab-job-{token}-{i}")
            futures[f], started[f] = job, started_name
        waiting = set(futures)
        stopped = False
        while waiting:
            time.sleep(POLL_PERIOD)            # a future's done() is local: no round trip
            done = {f for f in waiting if f.done()}
            waiting -= done
            state = stop.poll()                # its notice before the jobs it cancelled
            if state >= 1 and not stopped:
                stopped = True
                Event(stop_name, client=client).set()
            for fut in done:
                yield futures[fut], _result(fut, futures[fut])
            if state >= 2:
                yield from _kill(client, cluster, futures, started, waiting, kill_name)
                return
    finally:
        if cluster is None:                    # a shared scheduler outlives the batch
            _clear_events(client, [stop_name, kill_name, *started.values()])
        client.close()
        if cluster is not None:
            cluster.close()


def _clear_events(client, names) -> None:
    """A scheduler keeps an Event until it is cleared: a shared one would keep every
    batch's; best effort (the scheduler may be gone)."""
    from distributed import Event

    for name in names:
        try:
            Event(name, client=client).clear()
        except Exception:  # noqa: BLE001 - a closing or lost scheduler: nothing to keep
            return


def _result(fut, job) -> dict:
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
        return {"label": job.label, "out": job.out, "status": "failed",
                "seconds": 0.0, "rmse": None, "reference": None,
                "error": f"{job.label}: the Dask task failed "
                         f"({type(exc).__name__}: {exc})"}


def _kill(client, cluster, futures, started, waiting, kill_name):
    """The second signal: stop the unfinished jobs; yield those that had started as
    ``killed`` (the others were only queued: cancelled)."""
    from distributed import Event

    from renderlab.batch.jobs import _remove_stale_temporaries
    from renderlab.batch.local import killed_result

    Event(kill_name, client=client).set()     # a scheduler's workers: at the next write
    finished = [f for f in waiting if f.status == "finished"]
    for fut in finished:                      # before their worker goes with the result
        yield futures[fut], _result(fut, futures[fut])
    if cluster is not None:                   # ours: killed at once
        import signal

        # the nannies live in this process: asking the workers would wait for a busy one
        for nanny in cluster.workers.values():
            pid = getattr(nanny, "pid", None)
            if pid:
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
    unfinished = [f for f in waiting if f not in finished]
    client.cancel(unfinished)
    for fut in unfinished:
        if not Event(started[fut], client=client).is_set():
            continue
        if cluster is not None:               # a scheduler's job may still be writing
            _remove_stale_temporaries(Path(futures[fut].out))
        yield futures[fut], killed_result(futures[fut])
