"""The lab server's connections: how many, for how long, and the process's file limit.

uvicorn (0.57) has a keep-alive timeout, a concurrency limit (503 above it) and a header
size limit, but no timeout on receiving a request head and no cap on connections held open:
a client that connects and sends nothing, or half a request line, keeps its socket (a file
descriptor) for ever, and once the process runs out of descriptors ``accept`` fails with
EMFILE, logged with a traceback for every try. :func:`guarded_protocol` wraps uvicorn's own
HTTP protocol class (passed as ``uvicorn.Config(http=...)``, which takes an
``asyncio.Protocol`` class) without touching its internals: it sees the bytes received and,
through a transport that notes each write, the bytes sent, and

* closes a connection whose request head (up to its blank line) has not arrived within
  :data:`HEADER_TIMEOUT` seconds of the connection opening or of the server's last write
  on it (the previous response);
* keeps at most ``max_connections`` open: a connection opened past the cap closes the one
  waiting longest for a request head (half-open sockets go first; one being answered is
  never closed), or itself when every connection is being answered.

:func:`server_config` puts these together with uvicorn's own settings, sized from the
process's descriptor limit (:func:`raise_file_limit` raises the soft limit to the hard one
first), so the connections, one ``accept`` batch and the lab's own files always fit.
"""

from __future__ import annotations

import asyncio
import time
from collections import OrderedDict

__all__ = ["HEADER_TIMEOUT", "KEEP_ALIVE_TIMEOUT", "MAX_CONNECTIONS", "BACKLOG",
           "MAX_HEADER_BYTES", "guarded_protocol", "raise_file_limit", "connection_cap",
           "server_config"]

#: Seconds a connection may take to send a request head (after opening, or after the
#: server's last write on it).
HEADER_TIMEOUT = 10.0
#: uvicorn's ``timeout_keep_alive``: an idle connection is closed this long after a response.
KEEP_ALIVE_TIMEOUT = 5
#: Connections open at once, at most (a browser opens about six to one host); lowered when
#: the descriptor limit is small (:func:`connection_cap`).
MAX_CONNECTIONS = 512
#: The listening socket's queue, which is also how many connections asyncio accepts in one
#: go before any of them can be closed.
BACKLOG = 64
#: Descriptors kept for the lab's own files (scenes, meshes, images, references, libraries).
RESERVE_FILES = 256
#: A request head larger than this is answered 400 by uvicorn
#: (``h11_max_incomplete_event_size``; the page's requests are a few hundred bytes).
MAX_HEADER_BYTES = 16 * 1024
_HEAD_END = b"\r\n\r\n"


class _NotedTransport:
    """A transport that calls ``on_write`` before each write; everything else is the
    transport's own."""

    def __init__(self, transport, on_write):
        self._transport, self._on_write = transport, on_write

    def write(self, data) -> None:
        self._on_write()
        self._transport.write(data)

    def writelines(self, data) -> None:
        self._on_write()
        self._transport.writelines(data)

    def __getattr__(self, name):
        return getattr(self._transport, name)


def guarded_protocol(inner: type, *, header_timeout: float = HEADER_TIMEOUT,
                     max_connections: int = MAX_CONNECTIONS) -> type:
    """An ``asyncio.Protocol`` class for ``uvicorn.Config(http=...)``: ``inner`` (uvicorn's
    HTTP protocol class) behind the head deadline and the connection cap described above.

    Each call makes a class with its own count of connections (one per server).
    """

    class Guarded(asyncio.Protocol):
        def __init__(self, **kwargs):
            self.inner = inner(**kwargs)
            self.loop = kwargs.get("_loop") or asyncio.get_running_loop()
            self.transport = None
            self.timer = None
            self.tail = b""
            self.dropped = False

        # ---------------------------------------------------------- the deadline
        def _arm(self) -> None:
            if self.timer is not None:
                self.timer.cancel()
            self.waiting.pop(self, None)
            self.waiting[self] = time.monotonic()
            self.tail = b""
            self.timer = self.loop.call_later(header_timeout, self._drop)

        def _disarm(self) -> None:
            if self.timer is not None:
                self.timer.cancel()
                self.timer = None
            self.waiting.pop(self, None)

        def _drop(self) -> None:
            self._disarm()
            if self.transport is not None and not self.transport.is_closing():
                self.transport.close()

        # ---------------------------------------------------------- asyncio.Protocol
        def connection_made(self, transport) -> None:
            self.transport = transport
            if len(self.opened) >= max_connections:
                if not self.waiting:            # every connection is being answered
                    self.dropped = True
                    transport.close()
                    return
                next(iter(self.waiting))._drop()
            self.opened.add(self)
            self._arm()
            self.inner.connection_made(_NotedTransport(transport, self._arm))

        def data_received(self, data: bytes) -> None:
            if self.timer is not None:
                seen = self.tail + data
                if _HEAD_END in seen:
                    self._disarm()
                else:
                    self.tail = seen[-(len(_HEAD_END) - 1):]
            self.inner.data_received(data)

        def eof_received(self):
            return self.inner.eof_received()

        def connection_lost(self, exc) -> None:
            self._disarm()
            self.opened.discard(self)
            if not self.dropped:
                self.inner.connection_lost(exc)

        def pause_writing(self) -> None:
            self.inner.pause_writing()

        def resume_writing(self) -> None:
            self.inner.resume_writing()

    Guarded.__name__ = Guarded.__qualname__ = f"Guarded{inner.__name__}"
    # every open connection, and those waiting for a head in the order they began to
    Guarded.opened, Guarded.waiting = set(), OrderedDict()
    return Guarded


def raise_file_limit() -> int:
    """Raise this process's soft limit on open files to its hard limit; return the limit
    in force (unchanged when it cannot be raised)."""
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft == resource.RLIM_INFINITY:
        return 1 << 20
    want = hard if hard != resource.RLIM_INFINITY else max(soft, 1 << 16)
    if soft >= want:
        return soft
    try:
        resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))
    except (ValueError, OSError):
        return soft
    return want


def connection_cap(file_limit: int) -> int:
    """Connections allowed with ``file_limit`` descriptors: :data:`MAX_CONNECTIONS` at most,
    and never so many that they, a few ``accept`` batches in flight and
    :data:`RESERVE_FILES` would reach the limit."""
    return max(8, min(MAX_CONNECTIONS, file_limit - RESERVE_FILES - 4 * BACKLOG))


def server_config(app, *, log_level: str = "warning"):
    """The lab's ``uvicorn.Config``: uvicorn's h11 protocol behind :func:`guarded_protocol`,
    the keep-alive timeout, the header size limit, the backlog, and ``limit_concurrency``
    one above the connection cap (so the connections the guard keeps are served, and only
    requests in flight beyond the cap answer 503)."""
    import uvicorn
    from uvicorn.protocols.http.h11_impl import H11Protocol

    cap = connection_cap(raise_file_limit())
    return uvicorn.Config(app, log_level=log_level, lifespan="off", ws="none",
                          http=guarded_protocol(H11Protocol, max_connections=cap),
                          timeout_keep_alive=KEEP_ALIVE_TIMEOUT, limit_concurrency=cap + 1,
                          backlog=BACKLOG, h11_max_incomplete_event_size=MAX_HEADER_BYTES)
