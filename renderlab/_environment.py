"""The environment variables renderlab's kernels read, checked before numba starts.

numba reads ``NUMBA_NUM_THREADS`` and ``NUMBA_THREADING_LAYER`` when it is imported or at
its first parallel kernel; a bad value there is a traceback (``0``, ``-3``), a warning
and a silent fallback (``abc``), a crash with nothing printed (``100000`` threads) or a
traceback at the first kernel (an unknown layer). The command line checks them first
(:func:`check_environment`) and says what is wrong in one line per variable, exit 2. This
module imports nothing of numba unless a named threading layer must be tried.
"""

from __future__ import annotations

import importlib
import os
import sys

__all__ = ["environment_problems", "check_environment", "THREADING_LAYERS", "max_threads"]

#: numba's threading layer names: the kinds it picks among, then the layers themselves
#: (each the module of ``numba.np.ufunc`` numba loads for it).
_LAYER_KINDS = ("default", "safe", "forksafe", "threadsafe")
_MODULES = {"tbb": "tbbpool", "omp": "omppool", "workqueue": "workqueue"}
_LAYERS = tuple(_MODULES)
THREADING_LAYERS = _LAYER_KINDS + _LAYERS


def max_threads() -> int:
    """The cores this process may run on, the most threads numba is given (numba's own
    default count: the CPU affinity mask, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _threads_problem(value: str) -> str | None:
    cores = max_threads()
    expected = f"expected a whole number from 1 to {cores} (the cores this machine gives it)"
    text = value.strip()
    try:
        n = int(text)
    except ValueError:
        return f"NUMBA_NUM_THREADS={value!r}: not a whole number; {expected}"
    if not 1 <= n <= cores:
        return f"NUMBA_NUM_THREADS={value!r}: {expected}"
    return None


def _layer_problem(value: str, load: bool = True) -> str | None:
    name = value.strip().lower()
    names = ", ".join(THREADING_LAYERS)
    if name not in THREADING_LAYERS:
        return (f"NUMBA_THREADING_LAYER={value!r}: not a numba threading layer; expected one "
                f"of {names}")
    if name in _LAYERS and load:
        try:
            importlib.import_module(f"numba.np.ufunc.{_MODULES[name]}")
        except Exception as exc:  # noqa: BLE001 - ImportError, or the library's OSError
            return (f"NUMBA_THREADING_LAYER={value!r}: the {name} layer cannot be loaded here "
                    f"({type(exc).__name__}); use default, or one of {names} that is "
                    f"installed")
    return None


def environment_problems(environ=None) -> list[str]:
    """One line per environment variable set to a value renderlab cannot run with.

    Parameters
    ----------
    environ : mapping, optional
        Default ``os.environ``.

    Returns
    -------
    list of str
        Each names the variable, its value and what is valid; empty when all are fine.
    """
    environ = os.environ if environ is None else environ
    problems = []
    threads, layer = environ.get("NUMBA_NUM_THREADS"), environ.get("NUMBA_THREADING_LAYER")
    if threads is not None:
        problems.append(_threads_problem(threads))
    if layer is not None:
        # a named layer is tried by importing it, which imports numba: only with a thread
        # count numba accepts
        problems.append(_layer_problem(layer, load=not any(problems)))
    return [p for p in problems if p]


def check_environment() -> None:
    """Print :func:`environment_problems`' lines (``renderlab: error: ...``) and exit 2
    when there are any; return otherwise."""
    problems = environment_problems()
    if problems:
        for line in problems:
            print(f"renderlab: error: {line}", file=sys.stderr)
        raise SystemExit(2)
