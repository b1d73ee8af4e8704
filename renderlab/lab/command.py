"""``renderlab lab``: serve the lab page on 127.0.0.1 until Ctrl-C.

Each folder given lists its own scene files, not its sub-folders' (``renderlab.lab.paths``);
the ``--help`` text is in ``renderlab/cli.py``.
"""

from __future__ import annotations

import socket
from pathlib import Path

from renderlab.errors import RenderlabError
from renderlab.lab.connections import BACKLOG

__all__ = ["lab_command", "bind_loopback", "HOST"]

#: The only address the lab listens on.
HOST = "127.0.0.1"


def bind_loopback(port: int) -> socket.socket:
    """A listening socket on 127.0.0.1:``port`` (0: any free port); one line if taken."""
    if not 0 <= port <= 65535:
        raise RenderlabError(f"--port {port}: expected 0 (any free port) to 65535")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((HOST, port))
    except OSError as exc:
        sock.close()
        raise RenderlabError(f"--port {port}: cannot listen on {HOST}:{port} "
                             f"({exc.strerror or exc}); pick another with --port N, or "
                             f"--port 0 for any free one") from None
    sock.listen(BACKLOG)
    return sock


def make_app(targets, out, overrides=(), reference_root=Path("references"), worker="thread"):
    """The app for ``targets`` (folders and scene files), writing into ``out``; its jobs
    run as ``worker`` says (``LabSession``)."""
    from renderlab.lab.app import create_app
    from renderlab.lab.paths import SceneRoots
    from renderlab.lab.session import LabSession

    roots = SceneRoots(targets or [Path("configs")])
    return create_app(LabSession(roots, out, overrides, reference_roots=[reference_root],
                                 worker=worker))


def lab_command(targets, overrides, port: int, out, reference_root) -> int:
    """Serve the lab for ``targets`` on 127.0.0.1:``port``; returns 0 after Ctrl-C.

    Parameters
    ----------
    targets : list of Path
        Scene folders (their own scene files, not their sub-folders') and scene files
        (default ``configs/``).
    overrides : list of str
        Applied to every render before the page's own.
    port : int
    out : Path
        The lab's output folder.
    reference_root : Path
        The reference cache read (never written).
    """
    import uvicorn

    from renderlab.lab.connections import server_config

    # a job runs in a child process, killed at once when a newer job supersedes it
    app = make_app(targets, out, overrides, reference_root, worker="processes")
    session = app.state.session
    sock = None
    try:     # a one-line refusal below must not leave the warming job process behind
        if not session.roots.scenes():
            raise RenderlabError(f"no scene file (*.yaml) in {', '.join(map(str, targets))}")
        sock = bind_loopback(port)
        url = f"http://{HOST}:{sock.getsockname()[1]}/"
        print(f"renderlab lab: {len(session.roots.scenes())} scene(s) from "
              f"{', '.join(str(r.shown) for r in session.roots.roots.values())}; outputs in "
              f"{out}/; open {url}  (Ctrl-C stops)", flush=True)
        # timeouts and a cap on connections, sized from the file limit it raises first
        server = uvicorn.Server(server_config(app))
        server.run(sockets=[sock])
    except KeyboardInterrupt:   # uvicorn re-raises the Ctrl-C it handled, once stopped
        pass
    finally:
        session.worker.stop()
        if sock is not None:
            sock.close()
    print("renderlab lab: stopped")
    return 0
