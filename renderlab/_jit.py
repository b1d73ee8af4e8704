"""numba's on-disk kernel cache, keyed on every source of the package a kernel can reach.

numba's cache (``cache=True``) checks a compiled function against its own source file only
(numba's notes on caching: "cache invalidation fails to recognize changes in symbols
defined in a different file"), yet the machine code holds every jitted helper it calls
from other modules, inlined or linked, and the module constants it read
(``_PLANE_EPS = TOL.plane_side``). Left alone, a kernel whose helper changed in another
file would keep loading the old code from its cache, silently.

So every module that defines cached kernels ends with::

    from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

    key_cache_on_imports(globals())

which remakes the caches of the module's kernels (the dispatchers' public
``enable_caching``) with a numba *cache locator*, numba's documented extension point for
where a function is cached and when its cache is current (the classes
``NUMBA_CACHE_LOCATOR_CLASSES`` names): :class:`ImportClosureLocator`. renderlab names it
in numba's configuration only for those calls, so every other function, and the process
environment, are left as they were. The cache stays where numba would put it
(``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the source, else the user-wide folder),
and its source stamp is numba's own stamp of the defining file together with
:func:`closure_digest`, a hash of every file of the package the module imports, directly
or through other modules of the package (:func:`import_closure`, read off the files'
import statements: nothing is listed by hand). numba then treats a change in any of those
files as it treats one in the defining file: the cache index no longer matches, and the
kernel is compiled and cached again. Only numba's own files are written.

``tests/test_kernel_cache.py`` checks that every cached kernel of the package is keyed
this way, and that a kernel whose helper changed in another module runs the new code.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import threading
import warnings

from renderlab import _compile_log

__all__ = ["key_cache_on_imports", "import_closure", "closure_digest", "is_keyed",
           "ImportClosureLocator"]

# Import statements, found textually (each pattern starts with a literal, which the regex
# engine scans for: about 0.1 ms a file, where parsing the package's larger modules takes
# tens of milliseconds each). Anything that reads like an import counts, in code or not: a
# name that is no module of the package is dropped, and an extra file in the closure costs
# at most a recompile, never a stale kernel.
_WS = r"(?:[ \t]|\\\n)"    # a blank or a continued line
_FROM = re.compile(rf"from{_WS}+(\.*){_WS}*([\w.]*){_WS}+import{_WS}*"
                   r"(\((?:[^)#]|#[^\n]*)*\)|(?:[^\n\\;#]|\\\n)*)")
_IMPORT = re.compile(rf"import{_WS}+((?:[^\n\\;#(]|\\\n)*)")
_COMMENT = re.compile(r"#[^\n]*")

_LOCK = threading.Lock()
_user_locators = ""    # NUMBA_CACHE_LOCATOR_CLASSES as the user set it, while keying
_keyed: set = set()    # (module, qualname) of every kernel keyed in this process
_digests: dict = {}    # (module, file) -> closure digest, while keying one module
_file_cache: dict = {}
_warned = False


# ----------------------------------------------------------------------------- import closure
def _stat_key(path, stats: dict):
    if path not in stats:
        st = os.stat(path)
        stats[path] = (path, st.st_mtime_ns, st.st_size)
    return stats[path]


def _read(path, stats: dict):
    """The file's SHA-256 and the import targets in it, read once per file version."""
    key = _stat_key(path, stats)
    hit = _file_cache.get(key)
    if hit is None:
        with open(path, "rb") as fh:
            data = fh.read()
        hit = (hashlib.sha256(data).hexdigest(), _import_targets(data.decode("utf-8", "replace")))
        _file_cache[key] = hit
    return hit


def _names(items: str):
    items = _COMMENT.sub("", items.replace("\\\n", " ")).strip().strip("()")
    for item in items.split(","):
        words = item.split()
        if words:
            yield words[0]


def _import_targets(src: str):
    """``(level, module, names)`` per ``from`` import, ``(0, module, None)`` per ``import``."""
    out = []
    for m in _FROM.finditer(src):
        out.append((len(m.group(1)), m.group(2), tuple(_names(m.group(3)))))
    for m in _IMPORT.finditer(src):
        out.extend((0, name, None) for name in _names(m.group(1)))
    return out


class _Package:
    """Module names of one top-level package mapped to its files, without importing."""

    def __init__(self, top: str, root: str):
        self.top, self.root = top, root
        self._files: dict = {}
        self._imports: dict = {}

    def file(self, name: str):
        if name in self._files:
            return self._files[name]
        path = None
        parts = name.split(".")
        if parts[0] == self.top:
            base = os.path.join(self.root, *parts[1:])
            for candidate in (base + ".py", os.path.join(base, "__init__.py")):
                if os.path.isfile(candidate):
                    path = candidate
                    break
        self._files[name] = path
        return path

    def imports(self, name: str, path: str, stats: dict):
        """The package's modules that the module ``name`` (file ``path``) imports."""
        key = (name, _stat_key(path, stats))
        if key not in self._imports:
            self._imports[key] = self._find_imports(name, path, stats)
        return self._imports[key]

    def _find_imports(self, name: str, path: str, stats: dict):
        package = name if path.endswith("__init__.py") else name.rpartition(".")[0]
        found = set()
        for level, module, names in _read(path, stats)[1]:
            if level:
                parts = package.split(".")
                if level - 1 >= len(parts):
                    continue
                base = ".".join(parts[:len(parts) - (level - 1)])
                module = f"{base}.{module}" if module else base
            if names is None:       # import a.b.c: binds a, runs a, a.b and a.b.c
                parts = module.split(".")
                found.update(".".join(parts[:i]) for i in range(1, len(parts) + 1))
                continue
            for n in names or ("*",):
                sub = f"{module}.{n}"
                found.add(sub if n != "*" and self.file(sub) else module)
        return {m for m in found if self.file(m)}


_packages: dict = {}


def _package_of(name: str, path: str | None = None):
    top = name.partition(".")[0]
    top_file = getattr(sys.modules.get(top), "__file__", None)
    if top_file and os.path.basename(top_file) == "__init__.py":
        root = os.path.dirname(os.path.abspath(top_file))
    elif path and name == top:     # a lone module: its closure is itself
        root = os.path.dirname(os.path.abspath(path))
    else:
        raise LookupError(f"{name}: its top-level package {top!r} is not imported")
    if (top, root) not in _packages:
        _packages[top, root] = _Package(top, root)
    return _packages[top, root]


def import_closure(name: str, path: str | None = None, *, _stats=None) -> dict:
    """Every module of ``name``'s top-level package that ``name`` imports, transitively.

    Parameters
    ----------
    name : str
        A module name (``renderlab.shading.phong``); its package must be imported (its
        files are found from the top-level package's folder, nothing else is imported).
    path : str, optional
        The module's file, when it is not yet in ``sys.modules`` (the module itself counts
        as part of its closure).

    Returns
    -------
    dict
        Module name -> file, the module itself included, this module (``renderlab._jit``,
        which holds no kernel and no constant a kernel reads) left out.
    """
    stats = {} if _stats is None else _stats   # each file is looked at once per call
    pkg = _package_of(name, path)
    if path is None:
        path = getattr(sys.modules.get(name), "__file__", None) or pkg.file(name)
    if path is None:
        raise LookupError(f"{name}: no source file")
    seen = {name: os.path.abspath(path)}
    todo = [name]
    while todo:
        current = todo.pop()
        for dep in pkg.imports(current, seen[current], stats):
            if dep not in seen and dep != __name__:
                seen[dep] = pkg.file(dep)
                todo.append(dep)
    return seen


def closure_digest(name: str, path: str | None = None) -> str:
    """SHA-256 over the module names and file contents of :func:`import_closure`."""
    stats: dict = {}
    h = hashlib.sha256()
    for mod, file in sorted(import_closure(name, path, _stats=stats).items()):
        h.update(f"{mod}\0{_read(file, stats)[0]}\0".encode())
    return h.hexdigest()


# ----------------------------------------------------------------------------- numba's side
_NUMBA_DEFAULT_LOCATORS = ("UserProvidedCacheLocator", "InTreeCacheLocator",
                           "UserWideCacheLocator", "IPythonCacheLocator", "ZipCacheLocator")


def _numba_locator_classes():
    """The locator classes numba itself would try, in its order (honouring the user's
    ``NUMBA_CACHE_LOCATOR_CLASSES``)."""
    import importlib

    from numba.core import caching

    if _user_locators:
        classes = []
        for spec in _user_locators.split(","):
            spec = spec.strip()
            if "." in spec:
                module, _, cls = spec.rpartition(".")
                classes.append(getattr(importlib.import_module(module), cls))
            elif spec:
                classes.append(getattr(caching, spec))
        return classes
    defaults = getattr(getattr(caching, "CacheImpl", None), "_locator_classes", None)
    if defaults:
        return list(defaults)
    return [getattr(caching, n) for n in _NUMBA_DEFAULT_LOCATORS if hasattr(caching, n)]


class ImportClosureLocator:
    """A numba cache locator: numba's own choice of folder, stamped with the import closure.

    Wraps the locator numba would pick for the function and adds the function module's
    :func:`closure_digest` to its source stamp; everything else (folder, file names,
    writability checks) is numba's locator's.
    """

    def __init__(self, base, digest: str):
        self._base = base
        self._digest = digest

    @classmethod
    def from_function(cls, py_func, py_file):
        for locator_cls in _numba_locator_classes():
            if locator_cls is cls:
                continue
            base = locator_cls.from_function(py_func, py_file)
            if base is not None:
                key = (py_func.__module__, py_file)
                if key not in _digests:
                    _digests[key] = closure_digest(*key)
                return cls(base, _digests[key])
        return None

    def ensure_cache_path(self):
        return self._base.ensure_cache_path()

    def get_cache_path(self):
        return self._base.get_cache_path()

    def get_disambiguator(self):
        return self._base.get_disambiguator()

    def get_source_stamp(self):
        return (self._base.get_source_stamp(), self._digest)

    def __getattr__(self, name):  # what numba reads off its locators besides the above
        if name == "_base":
            raise AttributeError(name)
        return getattr(self._base, name)


def _cached_kernels(namespace: dict, name: str):
    from numba.core.dispatcher import Dispatcher

    seen, out = set(), []
    for value in namespace.values():
        if (isinstance(value, Dispatcher) and id(value) not in seen
                and getattr(value.py_func, "__module__", None) == name
                and value.stats.cache_path is not None):
            seen.add(id(value))
            out.append(value)
    return out


def key_cache_on_imports(namespace: dict) -> int:
    """Key the on-disk cache of a module's kernels on its import closure.

    Called as the last statement of a module that defines ``cache=True`` kernels, with its
    ``globals()``, before any of them has run (see the module docstring).

    Returns
    -------
    int
        How many kernels were keyed (0 on a numba without configurable cache locators,
        which is then warned about once).

    Raises
    ------
    RuntimeError
        A kernel of the module already ran: it may have loaded code the key would reject.
    """
    global _user_locators, _warned
    if os.environ.get(_compile_log.ENV):
        _compile_log.install()
    name = namespace["__name__"]
    kernels = _cached_kernels(namespace, name)
    if not kernels:
        return 0
    from numba.core import config

    if not hasattr(config, "CACHE_LOCATOR_CLASSES"):
        if not _warned:
            _warned = True
            warnings.warn("this numba cannot key renderlab's kernel cache on the modules "
                          "they import (it needs NUMBA_CACHE_LOCATOR_CLASSES); after a "
                          "change outside a kernel's own file, delete the numba cache",
                          RuntimeWarning, stacklevel=2)
        return 0
    ran = [k.py_func.__qualname__ for k in kernels if k.signatures]
    if ran:
        raise RuntimeError(f"{name}: {', '.join(ran)} ran before its cache was keyed "
                           f"(key_cache_on_imports must come before any kernel call)")
    with _LOCK:
        # numba reads its locator list when a dispatcher's cache is made: renderlab's
        # locator is named for these calls only, and it delegates to the user's list
        saved = config.CACHE_LOCATOR_CLASSES
        _user_locators = saved
        config.CACHE_LOCATOR_CLASSES = f"{__name__}.{ImportClosureLocator.__name__}"
        try:
            for kernel in kernels:
                kernel.enable_caching()
                _keyed.add((name, kernel.py_func.__qualname__))
        finally:
            config.CACHE_LOCATOR_CLASSES = saved
            _user_locators = ""
            _digests.clear()
    return len(kernels)


def is_keyed(dispatcher) -> bool:
    """Whether :func:`key_cache_on_imports` keyed this kernel's cache in this process."""
    return (dispatcher.py_func.__module__, dispatcher.py_func.__qualname__) in _keyed
