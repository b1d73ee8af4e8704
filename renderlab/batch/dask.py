"""The Dask executor: ``dask.distributed``.

No address: a ``LocalCluster`` of ``jobs`` worker processes, one thread each. An address
(``tcp://host:8786``, checked first: :func:`probe_scheduler`): any running scheduler
(``dask scheduler`` here, ``dask worker tcp://host:8786`` on each machine); the workers need renderlab installed and the scene,
output and reference folders at the same paths (a shared file system). Each task is
:func:`renderlab.batch.jobs.run_job`, as for the local executor.
"""

from __future__ import annotations

import socket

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


def run_dask(tasks, jobs: int = 1, root="references", compare: bool = True,
             scheduler: str | None = None, repeat: int | None = None):
    """Run ``tasks`` (``(Job, key)`` pairs) on Dask; yield ``(job, result)`` as each
    finishes."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:      # pragma: no cover - pinned in requirements.lock
        raise RenderlabError(f"--executor dask needs dask.distributed ({exc}); "
                             f"pip install 'dask[distributed]'") from None
    tasks = list(tasks)
    cluster = None
    if scheduler:
        scheduler_address = probe_scheduler(scheduler)
    try:
        if scheduler:
            client = Client(scheduler_address, timeout=f"{CONNECT_TIMEOUT:g}s")
        else:
            cluster = LocalCluster(n_workers=max(1, jobs), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   env={"NUMBA_NUM_THREADS": "1"} if jobs > 1 else {})
            client = Client(cluster)
    except (OSError, ValueError, TypeError) as exc:   # OSError includes TimeoutError
        raise RenderlabError(f"--scheduler {scheduler}: cannot reach the Dask scheduler "
                             f"({type(exc).__name__}: {exc}); start one with "
                             f"`dask scheduler`") from None
    threads = 1 if jobs > 1 else None
    try:
        futures = {}
        for job, key in tasks:
            f = client.submit(run_job, job, str(root), key, threads, compare, repeat, pure=False,
                              key=f"renderlab-job-{abs(hash((job.label, key)))}")
            futures[f] = job
        for fut in as_completed(list(futures)):
            job = futures[fut]
            try:
                yield job, fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
                yield job, {"label": job.label, "out": job.out, "status": "failed",
                            "seconds": 0.0, "rmse": None, "reference": None,
                            "error": f"{job.label}: the Dask task failed "
                                     f"({type(exc).__name__}: {exc})"}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
