"""The lab page's web app (Starlette): the page, its JSON API and the files it shows.

Routes
------
``GET /``                         the page (``static/index.html``; its JS and CSS are local)
``GET /api/scenes``               the scene ids served
``GET /api/form?scene=ID``        the scene's controls (``forms.py``), or its errors (422)
``GET /api/scene-file?scene=ID``  the scene file's text
``POST /api/render``              ``{"scene", "values": {path: text}}``: 202 ``{"job"}``, or
                                  422 ``{"errors": [{"line", "control"}]}``
``POST /api/reference``           the same, rendering the Mitsuba reference first
``GET /api/job/N``                a job's state (``worker.py``)
``GET /api/worker``               ``{"processes_ready"}``: warm job processes (``runner.py``)
``GET /api/history``              the session's (time, error) points, and ``plot``: them
                                  grouped by scene and method (``renderlab.lab.plot``)
``GET /out/PATH``                 a file of the output folder

Refused paths (absolute, ``..``, symlinks out of their folder) answer 403, unknown ones
404, in JSON ``{"error": line}``. Only requests addressed to the loopback host are served
(``Host`` 127.0.0.1 / localhost: a page elsewhere cannot reach the lab by DNS rebinding),
and posts must be JSON from the lab's own origin. A request body over 1 MB is refused (413)
before it is read (``body_limit.py``).
"""

from __future__ import annotations

from pathlib import Path

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Route

from renderlab.lab.body_limit import BodyLimit
from renderlab.lab.paths import LabPathError, confined_file
from renderlab.lab.session import LabSession

__all__ = ["create_app", "LOOPBACK_HOSTS", "STATIC"]

STATIC = Path(__file__).parent / "static"
_STATIC_FILES = {"lab.js": "text/javascript", "plot.js": "text/javascript",
                 "lab.css": "text/css"}
#: Host headers served: the loopback names.
LOOPBACK_HOSTS = ["127.0.0.1", "localhost", "[::1]", "::1"]
_NO_STORE = {"Cache-Control": "no-store"}
#: The page loads nothing from elsewhere (it works offline), and is never framed.
_CSP = ("default-src 'self'; img-src 'self' data:; connect-src 'self'; "
        "frame-ancestors 'none'; form-action 'none'")


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


def create_app(session: LabSession) -> Starlette:
    """The Starlette app serving ``session``."""

    def page(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", media_type="text/html",
                            headers={**_NO_STORE, "Content-Security-Policy": _CSP})

    def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in _STATIC_FILES:
            return _error(404, f"static file {name!r}: not found")
        return FileResponse(STATIC / name, media_type=_STATIC_FILES[name], headers=_NO_STORE)

    def scenes(request: Request) -> Response:
        return JSONResponse({"scenes": session.roots.scenes(),
                             "roots": list(session.roots.roots)})

    def form(request: Request) -> Response:
        scene_id = request.query_params.get("scene", "")
        result, errors = session.check(scene_id, {})
        if errors is not None:
            return JSONResponse({"scene": scene_id, "errors": errors}, status_code=422)
        return JSONResponse(session.form(scene_id))

    def scene_file(request: Request) -> Response:
        path = session.roots.resolve(request.query_params.get("scene", ""))
        return PlainTextResponse(Path(path).read_text(encoding="utf-8", errors="replace"))

    async def _body(request: Request) -> dict:
        if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
            raise LabPathError(415, "expected a JSON body (Content-Type: application/json)")
        origin = request.headers.get("origin")
        if origin is not None and origin.split("://", 1)[-1] != request.headers.get("host"):
            raise LabPathError(403, f"origin {origin!r}: requests come from the lab page only")
        try:
            body = await request.json()
        except ValueError:
            raise LabPathError(400, "the body is not JSON") from None
        if not isinstance(body, dict) or not isinstance(body.get("values", {}), dict):
            raise LabPathError(400, 'expected {"scene": ID, "values": {path: text}}')
        return body

    def _submit(body: dict, kind: str) -> Response:
        scene_id = body.get("scene", "")
        try:
            loaded, errors = session.check(scene_id, body.get("values", {}))
        except ValueError as exc:           # a path that is no control
            return _error(400, str(exc))
        if errors is not None:
            return JSONResponse({"errors": errors}, status_code=422)
        _, _, overrides, notes = loaded
        job = session.submit(scene_id, overrides, kind)
        return JSONResponse({"job": job, "overrides": overrides, "notes": notes},
                            status_code=202)

    async def render(request: Request) -> Response:
        from starlette.concurrency import run_in_threadpool

        return await run_in_threadpool(_submit, await _body(request), "render")

    async def reference(request: Request) -> Response:
        from starlette.concurrency import run_in_threadpool

        return await run_in_threadpool(_submit, await _body(request), "reference")

    def job(request: Request) -> Response:
        state = session.worker.state(int(request.path_params["job"]))
        if state is None:
            return _error(404, f"job {request.path_params['job']}: unknown")
        return JSONResponse(state, headers=_NO_STORE)

    def worker(request: Request) -> Response:
        return JSONResponse({"processes_ready": session.worker.processes_ready()},
                            headers=_NO_STORE)

    def history(request: Request) -> Response:
        return JSONResponse({"points": list(session.history), "plot": session.plot()},
                            headers=_NO_STORE)

    def out_file(request: Request) -> Response:
        path = confined_file(session.out, request.path_params["path"])
        return FileResponse(path, headers=_NO_STORE)

    def refused(request: Request, exc: LabPathError) -> Response:
        return _error(exc.status, str(exc))

    routes = [Route("/", page), Route("/static/{name}", static),
              Route("/api/scenes", scenes), Route("/api/form", form),
              Route("/api/scene-file", scene_file),
              Route("/api/render", render, methods=["POST"]),
              Route("/api/reference", reference, methods=["POST"]),
              Route("/api/job/{job:int}", job), Route("/api/worker", worker),
              Route("/api/history", history),
              Route("/out/{path:path}", out_file)]
    app = Starlette(routes=routes,
                    middleware=[Middleware(BodyLimit),
                                Middleware(TrustedHostMiddleware, allowed_hosts=LOOPBACK_HOSTS)],
                    exception_handlers={LabPathError: refused})
    app.state.session = session
    return app
