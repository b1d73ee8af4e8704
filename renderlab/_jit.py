"""numba on-disk caches that follow the sources they depend on, and load lightly.

numba's cache (``cache=True``) keys a compiled function on its own source file only, yet
its machine code includes every jitted function it calls from other modules. A kernel that
calls the rasterizer's edge helpers or the lighting code would keep running the old code
from its cache after those files change. Modules call :func:`refresh_stale_caches` (or
:func:`refresh_module_caches`) at import to flush such caches when a dependency changed.
:func:`light_cache_loads` lets a process that only loads cached kernels skip numba's
compiler set-up.
"""

from __future__ import annotations

import hashlib
import os

__all__ = ["refresh_stale_caches", "refresh_module_caches", "light_cache_loads"]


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


_LIGHT_LOAD_ENV = "RENDERLAB_NUMBA_LIGHT_LOAD"


def light_cache_loads() -> bool:
    """Load cached kernels without initializing numba's whole compiler first.

    Before it loads a kernel from its on-disk cache, numba refreshes its target context:
    it imports and registers the implementation of every Python and NumPy feature it can
    compile (``numba.np.linalg`` pulls in SciPy's BLAS, ``numba.np.arraymath``,
    ``numba.typed``...). A cached kernel is machine code linked with what it calls, so
    all it needs from that is numba's runtime (NRT) for arrays it allocates; parallel
    kernels start their thread pool themselves (numba's ``reload_init``). Skipping the
    rest saves about 20 MB of resident memory and 0.2 s on the first render of a process
    (a tiny scene: +73 -> +51 MB and 0.41 -> 0.21 s; the 1M-triangle UV sphere's peak RSS
    334 -> 311 MB). A kernel whose environment names a numba module (``numba.np.
    arraymath``) still imports that module when it loads. A cache miss still compiles,
    and numba's compiler refreshes the context itself, so nothing is lost then.

    Installed by :func:`renderlab.render` before its first kernel;
    ``RENDERLAB_NUMBA_LIGHT_LOAD=0`` in the environment keeps it off for the process.
    Applied only when numba's ``Cache.load_overload`` still has the shape it was written
    against (refresh, then ``_load_overload`` under the IO guard), so another numba
    version is left alone.

    Returns
    -------
    bool
        Whether light loading is active.
    """
    from numba.core import caching

    current = caching.Cache.load_overload
    if getattr(current, "_renderlab_light", False):
        return True
    if os.environ.get(_LIGHT_LOAD_ENV, "1").strip().lower() in ("0", "false", "no", "off"):
        return False
    names = getattr(getattr(current, "__code__", None), "co_names", ())
    if not {"refresh", "_guard_against_spurious_io_errors", "_load_overload"} <= set(names):
        return False
    from numba.core.runtime import rtsys

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)
        # None when the guard swallowed an IO error, as numba's own method

    load_overload._renderlab_light = True
    load_overload.__doc__ = current.__doc__
    caching.Cache.load_overload = load_overload
    return True
