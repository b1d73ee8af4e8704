"""numba on-disk caches that follow the sources they depend on.

numba's cache (``cache=True``) keys a compiled function on its own source file only, yet
its machine code includes every jitted function it calls from other modules. A kernel that
calls the rasterizer's edge helpers or the lighting code would keep running the old code
from its cache after those files change. Modules call :func:`refresh_stale_caches` (or
:func:`refresh_module_caches`) at import to flush such caches when a dependency changed.
"""

from __future__ import annotations

import hashlib
import os

__all__ = ["refresh_stale_caches", "refresh_module_caches"]


def refresh_stale_caches(*dispatchers, depends_on=()):
    """Flush the on-disk numba caches of kernels whose callees' source changed.

    A hash of ``depends_on`` is kept beside each kernel's cache index, and the cache is
    flushed when it differs (see the module docstring for why).

    Parameters
    ----------
    *dispatchers : numba dispatchers compiled with ``cache=True``
    depends_on : tuple of str
        Source files the kernels call into.
    """
    h = hashlib.sha256()
    for path in depends_on:
        with open(path, "rb") as fh:
            h.update(fh.read())
    stamp = h.hexdigest()
    for d in dispatchers:
        cache = getattr(d, "_cache", None)
        try:
            stamp_path = os.path.join(cache.cache_path, f"{d.py_func.__module__}."
                                      f"{d.py_func.__qualname__}.deps")
        except (AttributeError, TypeError):  # caching disabled for this dispatcher
            continue
        try:
            with open(stamp_path) as fh:
                if fh.read() == stamp:
                    continue
        except OSError:
            pass
        try:
            cache.flush()
            with open(stamp_path, "w") as fh:
                fh.write(stamp)
        except OSError:  # a read-only cache location: numba falls back on its own
            pass


def refresh_module_caches(namespace: dict, depends_on) -> None:
    """Flush the caches of every numba dispatcher defined in a module (``globals()``)."""
    from numba.core.registry import CPUDispatcher

    name = namespace.get("__name__")
    dispatchers = [v for v in namespace.values()
                   if isinstance(v, CPUDispatcher) and v.py_func.__module__ == name]
    refresh_stale_caches(*dispatchers, depends_on=tuple(depends_on))
