"""A request body limit for the lab's app, as pure ASGI middleware.

The page posts a few hundred bytes of JSON. :class:`BodyLimit` answers 413 to a request
whose ``Content-Length`` is over :data:`MAX_BODY` before any of its body is read, stops
reading a body sent without one (chunked) once it passes the limit and answers 413 then,
and answers 408 to a body that has not arrived in full within :data:`BODY_TIMEOUT` seconds.
Each of these answers closes the connection (``Connection: close``), so the rest of the
body is never read.
"""

from __future__ import annotations

import asyncio
import json

__all__ = ["BodyLimit", "MAX_BODY", "BODY_TIMEOUT"]

#: Bytes of request body accepted.
MAX_BODY = 1 << 20
#: Seconds a request's body may take to arrive, from the request head.
BODY_TIMEOUT = 10.0


class _Refused(Exception):
    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def _too_large(what: str) -> _Refused:
    return _Refused(413, f"request body {what}: more than the {MAX_BODY >> 20} MB the lab "
                         f"accepts (its requests are small JSON)")


class BodyLimit:
    """ASGI middleware: the body limit and timeout above, for ``app``."""

    def __init__(self, app, max_body: int = MAX_BODY, timeout: float = BODY_TIMEOUT):
        self.app, self.max_body, self.timeout = app, max_body, timeout

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def noted_send(message):
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            self._check_length(scope)
            await self.app(scope, self._limited(receive), noted_send)
        except _Refused as exc:
            if started:     # the app answered already (it read no more than the limit)
                return
            body = json.dumps({"error": str(exc)}).encode()
            await send({"type": "http.response.start", "status": exc.status,
                        "headers": [(b"content-type", b"application/json"),
                                    (b"content-length", str(len(body)).encode()),
                                    (b"connection", b"close")]})
            await send({"type": "http.response.body", "body": body})

    def _check_length(self, scope) -> None:
        for name, value in scope.get("headers", ()):
            if name.lower() == b"content-length":
                try:
                    length = int(value)
                except ValueError:
                    raise _Refused(400, f"Content-Length {value[:40]!r}: not a number") from None
                if length > self.max_body:
                    raise _too_large(f"of {length} bytes (Content-Length)")

    def _limited(self, receive):
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.timeout
        state = {"bytes": 0, "done": False}

        async def limited_receive():
            if state["done"]:        # the body is in: later calls wait for a disconnect
                return await receive()
            try:
                message = await asyncio.wait_for(receive(), max(0.0, deadline - loop.time()))
            except asyncio.TimeoutError:
                raise _Refused(408, f"request body: not received within {self.timeout:g} s; "
                                    f"send it at once") from None
            if message["type"] == "http.request":
                state["bytes"] += len(message.get("body", b""))
                if state["bytes"] > self.max_body:
                    raise _too_large(f"past {self.max_body} bytes (sent without a length)")
                state["done"] = not message.get("more_body", False)
            else:
                state["done"] = True
            return message

        return limited_receive
