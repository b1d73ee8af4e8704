"""What numba compiled and which cached kernels it loaded, per process, for a check.

Set ``RENDERLAB_COMPILE_LOG=/path/to/log`` and every renderlab process started with it
(and every process those start: batch workers, the lab's job processes) appends one JSON
line per event to that file:

* ``{"event": "compile", "pid": ..., "function": "module.qualname", "args": "..."}``
  when numba compiles a kernel (a cache miss: numba's ``numba:compile`` event);
* ``{"event": "load", "pid": ..., "path": ".../name.py311.3.nbc"}`` when a kernel's
  machine code is read from numba's cache (Python's ``open`` audit event).

``tests/test_warm_after_venv.py`` uses it to show that, once ``make venv`` has run the
warm-up, rendering the project's scenes compiles nothing. Each line is one ``os.write``
on a file opened with ``O_APPEND``, so concurrent processes do not interleave lines.
Nothing is installed unless the variable is set.
"""

from __future__ import annotations

import json
import os
import sys

__all__ = ["ENV", "install"]

ENV = "RENDERLAB_COMPILE_LOG"
_installed: list = []


def _writer(path: str):
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def write(record: dict) -> None:
        record["pid"] = os.getpid()
        os.write(fd, (json.dumps(record) + "\n").encode())
    return write


def install() -> bool:
    """Start logging when ``RENDERLAB_COMPILE_LOG`` is set; once per process.

    Returns
    -------
    bool
        True when the log is (now) being written.
    """
    path = os.environ.get(ENV)
    if not path:
        return False
    if _installed:
        return _installed[0] is not None
    try:
        write = _writer(path)
    except OSError as exc:    # a log nobody can write must not stop the render it watches
        _installed.append(None)
        print(f"renderlab: warning: {ENV}={path}: cannot be written ({exc.strerror}); "
              f"nothing is logged: point it at a file in a writable folder",
              file=sys.stderr, flush=True)
        return False
    from numba.core import event


    class _Compiles(event.Listener):
        def on_start(self, ev):
            d = ev.data["dispatcher"]
            write({"event": "compile",
                   "function": f"{d.py_func.__module__}.{d.py_func.__qualname__}",
                   "args": str(ev.data["args"])})

        def on_end(self, ev):
            pass

    def _loads(name, args):
        if name == "open" and isinstance(args[0], str) and args[0].endswith(".nbc"):
            write({"event": "load", "path": args[0]})

    event.register("numba:compile", _Compiles())
    sys.addaudithook(_loads)
    _installed.append(path)
    return True
