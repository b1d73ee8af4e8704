"""numba's on-disk kernel cache follows every source a kernel reaches (``renderlab/_jit.py``).

numba alone checks a cached kernel against its own file only: a kernel whose jitted helper
or imported constant changed in another module would load its old machine code. These
tests change a helper in a package on disk and check that the kernel then runs the new
code (and that numba alone, without the key, does run the old code: the hazard is real);
that the real package's kernels recompile when a module they import changes and load from
the cache otherwise; that every cached kernel of renderlab is keyed; and that nothing of
numba or of the process environment is altered on the way.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import pkgutil
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import renderlab
from renderlab import _jit

ROOT = Path(__file__).resolve().parents[1]


def _child(code: str, cwd: Path, env=None) -> dict:
    """Run ``code`` in a fresh interpreter in ``cwd`` (first on its path; no bytecode
    written, so an edited source is always read again) with numba's default cache folder
    unless ``env`` names one, and return the JSON its last line prints."""
    full = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    full.update(PYTHONDONTWRITEBYTECODE="1", PYTHONPATH=str(cwd), **(env or {}))
    proc = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=full,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------- a probe package
_HELPER = '''
from numba import njit

OFFSET = {offset}


@njit(cache=True)
def helper(x):
    return x + {step}
'''

_KERNEL = '''
from numba import njit

from .helper import OFFSET, helper


@njit(cache=True)
def kernel(x):
    return helper(x) + OFFSET
'''

_FOOTER = '''

from renderlab._jit import key_cache_on_imports  # noqa: E402

key_cache_on_imports(globals())
'''

_PROBE = '''
import json
from probe import kernel, unkeyed
out = {}
for name, mod in (("keyed", kernel), ("unkeyed", unkeyed)):
    value = mod.kernel(1.0)
    stats = mod.kernel.stats
    out[name] = {"value": value, "hits": sum(stats.cache_hits.values()),
                 "misses": sum(stats.cache_misses.values()), "path": stats.cache_path}
print(json.dumps(out))
'''


def _probe_package(tmp: Path, offset=0.0, step=1.0) -> Path:
    pkg = tmp / "probe"
    pkg.mkdir(parents=True, exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "helper.py").write_text(_HELPER.format(offset=offset, step=step))
    (pkg / "kernel.py").write_text(_KERNEL + _FOOTER)
    (pkg / "unkeyed.py").write_text(_KERNEL)          # numba's cache alone
    (pkg / "unrelated.py").write_text("VALUE = 1\n")
    return tmp


@pytest.mark.parametrize("where", ["in-tree", "NUMBA_CACHE_DIR"])
def test_a_kernel_runs_its_changed_helper_not_the_cached_code(tmp_path, where):
    env = {}
    if where == "NUMBA_CACHE_DIR":
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
    src = _probe_package(tmp_path / "src")

    first = _child(_PROBE, src, env)
    assert first["keyed"]["value"] == 2.0 and first["keyed"]["misses"] == 1
    if where == "NUMBA_CACHE_DIR":   # numba's choice of folder is kept
        assert first["keyed"]["path"].startswith(env["NUMBA_CACHE_DIR"])
    else:
        assert first["keyed"]["path"] == str(src / "probe" / "__pycache__")

    again = _child(_PROBE, src, env)           # nothing changed: loaded, not compiled
    assert again["keyed"] == {**first["keyed"], "hits": 1, "misses": 0}

    (src / "probe" / "unrelated.py").write_text("VALUE = 2\n")   # not imported by kernel
    assert _child(_PROBE, src, env)["keyed"]["hits"] == 1

    _probe_package(src, step=10.0)               # the helper's code changes
    changed = _child(_PROBE, src, env)
    assert changed["keyed"]["value"] == 11.0, "the kernel ran its stale cached helper"
    assert changed["keyed"]["misses"] == 1
    # numba's cache alone keeps the old machine code: what the key is there for
    assert changed["unkeyed"]["value"] == 2.0

    _probe_package(src, step=10.0, offset=5.0)   # an imported constant changes
    constant = _child(_PROBE, src, env)
    assert constant["keyed"]["value"] == 16.0
    assert constant["unkeyed"]["value"] == 2.0

    assert _child(_PROBE, src, env)["keyed"] == {**constant["keyed"], "hits": 1,
                                                   "misses": 0}


# ----------------------------------------------------------------------------- the real package
_CULLING = '''
import json
import numpy as np
from renderlab import culling
verts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
faces = np.array([[0, 1, 2]], np.int32)
culling._object_bounds(verts, faces, np.zeros(1, np.int32), 1)
stats = culling._object_bounds.stats
print(json.dumps({"hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values())}))
'''


def test_the_packages_kernels_recompile_when_a_module_they_import_changes(tmp_path):
    """A copy of renderlab: ``culling`` imports ``shading.illumination`` (whose kernels it
    calls) and not ``color.srgb``."""
    copy = tmp_path / "copy"
    shutil.copytree(ROOT / "renderlab", copy / "renderlab",
                    ignore=shutil.ignore_patterns("__pycache__"))
    closure = _jit.import_closure("renderlab.culling")
    assert "renderlab.shading.illumination" in closure
    assert "renderlab.color.srgb" not in closure

    assert _child(_CULLING, copy)["misses"] == 1
    assert _child(_CULLING, copy) == {"hits": 1, "misses": 0}
    with open(copy / "renderlab/color/srgb.py", "a") as fh:
        fh.write("\n# an edit outside the kernel's imports\n")
    assert _child(_CULLING, copy) == {"hits": 1, "misses": 0}
    with open(copy / "renderlab/shading/illumination.py", "a") as fh:
        fh.write("\n# an edit to a module the kernel imports\n")
    assert _child(_CULLING, copy) == {"hits": 0, "misses": 1}
    assert _child(_CULLING, copy) == {"hits": 1, "misses": 0}


def _numba_modules():
    for info in pkgutil.walk_packages(renderlab.__path__, "renderlab."):
        spec = importlib.util.find_spec(info.name)
        if spec.origin and spec.origin.endswith(".py") and "numba" in Path(
                spec.origin).read_text(encoding="utf-8"):
            yield importlib.import_module(info.name)


def test_every_cached_kernel_of_renderlab_is_keyed():
    """A module with ``cache=True`` kernels and no ``key_cache_on_imports(globals())``
    footer (or a kernel the footer cannot see) fails here, by name."""
    import gc

    from numba.core.dispatcher import Dispatcher

    modules = list(_numba_modules())
    assert len(modules) > 15
    kernels = [o for o in gc.get_objects() if isinstance(o, Dispatcher)
               and str(getattr(o.py_func, "__module__", "")).startswith("renderlab.")
               and o.stats.cache_path is not None]
    assert len(kernels) > 100
    unkeyed = sorted(f"{k.py_func.__module__}.{k.py_func.__qualname__}"
                     for k in kernels if not _jit.is_keyed(k))
    assert not unkeyed, f"cached kernels outside the import-closure key: {unkeyed}"


def test_each_closure_holds_the_kernels_and_modules_the_module_refers_to():
    """Two derivations agree: the modules named in a numba module's globals (kernels it
    calls, modules it uses) are all in the closure read off its import statements; and the
    helpers that were once listed by hand are there."""
    from numba.core.dispatcher import Dispatcher

    for mod in _numba_modules():
        if mod is _jit:
            continue
        closure = _jit.import_closure(mod.__name__)
        assert "renderlab._jit" not in closure
        for value in vars(mod).values():
            origin = None
            if isinstance(value, Dispatcher):
                origin = value.py_func.__module__
            elif type(value) is type(os) and value.__name__.startswith("renderlab."):
                origin = value.__name__
            if origin and origin.startswith("renderlab.") and origin != "renderlab._jit":
                assert origin in closure, (mod.__name__, origin)
    expected = {
        "renderlab.shading.phong": {"shading.illumination", "tolerances"},
        "renderlab.shading.fast_phong.kernel": {"shading.illumination", "tolerances"},
        "renderlab.shading.composite": {"raster.fragment_lists"},
        "renderlab.raster.rasterize": {"raster.setup", "tolerances"},
        "renderlab.visibility.abuffer.kernel": {"raster.rasterize", "raster.setup",
                                                "raster.core", "tolerances"},
        "renderlab.visibility.depth_sort.kernel": {"raster.core", "raster.setup",
                                                   "tolerances"},
    }
    for name, deps in expected.items():
        assert {f"renderlab.{d}" for d in deps} <= set(_jit.import_closure(name)), name


def test_closure_digest_follows_imported_files_only(tmp_path, monkeypatch):
    src = _probe_package(tmp_path)
    monkeypatch.syspath_prepend(str(src))
    import probe  # noqa: F401  (the package the closure is read in)

    try:
        path = str(src / "probe" / "kernel.py")
        closure = _jit.import_closure("probe.kernel", path)
        assert set(closure) == {"probe.kernel", "probe.helper"}
        before = _jit.closure_digest("probe.kernel", path)
        (src / "probe" / "unrelated.py").write_text("VALUE = 3\n")
        assert _jit.closure_digest("probe.kernel", path) == before
        (src / "probe" / "helper.py").write_text(_HELPER.format(offset=0.0, step=20.0))
        assert _jit.closure_digest("probe.kernel", path) != before
    finally:
        for name in [m for m in sys.modules if m == "probe" or m.startswith("probe.")]:
            del sys.modules[name]


def test_import_statements_are_read_in_every_form():
    src = textwrap.dedent('''
        from . import a, b as c  # x
        from ..pkg.mod import (x,  # see f(y)
            y)
        import renderlab.raster.setup as s, os
        from .m import \\
            q
        x = 1; import renderlab.tolerances
        if x: from .n import z
        def f():
            from renderlab import errors
    ''')
    found = set(_jit._import_targets(src))
    assert {(1, "", ("a", "b")), (2, "pkg.mod", ("x", "y")), (1, "m", ("q",)),
            (1, "n", ("z",)), (0, "renderlab", ("errors",))} <= found
    assert {(0, "renderlab.raster.setup", None), (0, "os", None),
            (0, "renderlab.tolerances", None)} <= found


_UNTOUCHED = f'''
import json, os, sys
env = dict(os.environ)
import numba
from numba.core import caching, config
locators = config.CACHE_LOCATOR_CLASSES
import renderlab
scene = renderlab.load_scene({str(ROOT / "configs/spheres-shading.yaml")!r},
                             ["image.width=24", "image.height=16"])
renderlab.render(scene)
print(json.dumps({{
    "env": dict(os.environ) == env,
    "locators": config.CACHE_LOCATOR_CLASSES == locators,
    "load_overload": caching.Cache.load_overload.__module__ + "."
                     + caching.Cache.load_overload.__qualname__,
}}))
'''


def test_rendering_leaves_numba_and_the_environment_as_they_were(tmp_path):
    out = _child(_UNTOUCHED, tmp_path)
    assert out == {"env": True, "locators": True,
                   "load_overload": "numba.core.caching.Cache.load_overload"}
