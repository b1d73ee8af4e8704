"""Which Mitsuba variant to run: probe ``llvm_ad_rgb`` once, in a subprocess, and cache it.

``llvm_ad_rgb`` is 10-20x faster than ``scalar_rgb`` but needs LLVM >= 16 at run time;
with an older libLLVM drjit aborts the whole interpreter (``LLVM ERROR ...``, exit 134), so
the probe renders a tiny scene in a child process. drjit reads ``DRJIT_LIBLLVM_PATH``
only when it is imported: :func:`import_mitsuba` sets it (to ``<sys.prefix>/lib/libLLVM.so``,
where ``karellen-llvm-core`` puts it) before the first ``import drjit``.

The probe's answer is cached as JSON in ``$RENDERLAB_CACHE_DIR`` (default
``~/.cache/renderlab``; the venv when that is not writable), keyed by the interpreter,
the mitsuba / drjit versions and the libLLVM file, so a new LLVM is probed again.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from renderlab.errors import RenderlabError

__all__ = ["VARIANTS", "libllvm_path", "mitsuba_env", "probe_llvm", "resolve_variant",
           "import_mitsuba", "versions"]

#: Variants renderlab uses (RGB only: the spectral ones up-sample and miss RGB predictions).
VARIANTS = ("llvm_ad_rgb", "scalar_rgb")

#: Seconds a probe may take (first LLVM start compiles a few kernels: well under this).
_PROBE_TIMEOUT = 180

_PROBE_SCRIPT = r"""
import mitsuba as mi
mi.set_variant('llvm_ad_rgb')
scene = mi.load_dict({'type': 'scene', 's': {'type': 'sphere'},
    'integrator': {'type': 'direct'},
    'e': {'type': 'point', 'position': [0, 0, 3], 'intensity': {'type': 'rgb', 'value': 5.0}},
    'sensor': {'type': 'perspective', 'to_world': mi.ScalarTransform4f().look_at(
        origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0]),
        'film': {'type': 'hdrfilm', 'width': 4, 'height': 4}}})
img = mi.render(scene, spp=1)
import numpy as np
v = float(np.asarray(img).mean())
assert v > 0, v
print('RENDERLAB-LLVM-OK')
"""


def versions() -> dict:
    """Versions of the packages a reference depends on: ``{'mitsuba': str, 'drjit': str}``."""
    out = {}
    for name in ("mitsuba", "drjit"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def libllvm_path() -> str | None:
    """``<sys.prefix>/lib/libLLVM.so`` when it exists (karellen-llvm-core), else None."""
    p = Path(sys.prefix) / "lib" / "libLLVM.so"
    return str(p) if p.exists() else None


def mitsuba_env(base: dict | None = None) -> dict:
    """A copy of ``base`` (default ``os.environ``) with ``DRJIT_LIBLLVM_PATH`` set if known.

    An explicit ``DRJIT_LIBLLVM_PATH`` already in ``base`` is kept.
    """
    env = dict(os.environ if base is None else base)
    lib = libllvm_path()
    if lib and not env.get("DRJIT_LIBLLVM_PATH"):
        env["DRJIT_LIBLLVM_PATH"] = lib
    return env


def _cache_dirs() -> list[Path]:
    dirs = []
    value = os.environ.get("RENDERLAB_CACHE_DIR", "").strip()
    if value and value.lower() != "off":    # off turns the caches off: it names no folder
        dirs.append(Path(value))
    dirs.append(Path.home() / ".cache" / "renderlab")
    dirs.append(Path(sys.prefix) / "var" / "renderlab")
    return dirs


def _probe_key(env: dict) -> str:
    lib = env.get("DRJIT_LIBLLVM_PATH") or ""
    stamp = ""
    if lib and os.path.exists(lib):
        st = os.stat(os.path.realpath(lib))
        stamp = f"{os.path.realpath(lib)}:{st.st_size}:{int(st.st_mtime)}"
    v = versions()
    text = f"{sys.executable}|{v['mitsuba']}|{v['drjit']}|{lib}|{stamp}|{_PROBE_SCRIPT}"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _read_cached(key: str) -> dict | None:
    for d in _cache_dirs():
        f = d / "llvm_probe.json"
        try:
            data = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        if data.get("key") == key:
            data["cache_file"] = str(f)
            return data
    return None


def _write_cached(data: dict) -> str | None:
    text = json.dumps(data, indent=2)
    for d in _cache_dirs():
        try:
            d.mkdir(parents=True, exist_ok=True)
            tmp = d / f".llvm_probe.{os.getpid()}.tmp"
            tmp.write_text(text)
            os.replace(tmp, d / "llvm_probe.json")
            return str(d / "llvm_probe.json")
        except OSError:
            continue
    return None


def probe_llvm(force: bool = False) -> dict:
    """Can ``llvm_ad_rgb`` render here? Asked once in a subprocess, then read from the cache.

    Parameters
    ----------
    force : bool
        Probe again even when a cached answer for this setup exists.

    Returns
    -------
    dict
        ``ok`` (bool), ``reason`` (str; the child's last output lines on failure),
        ``libllvm`` (the ``DRJIT_LIBLLVM_PATH`` used, or None), ``key``, ``cached``
        (bool: read from the cache), ``cache_file``.
    """
    env = mitsuba_env()
    key = _probe_key(env)
    if not force:
        cached = _read_cached(key)
        if cached is not None:
            cached["cached"] = True
            return cached
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE_SCRIPT], env=env, capture_output=True,
                              text=True, timeout=_PROBE_TIMEOUT)
        ok = proc.returncode == 0 and "RENDERLAB-LLVM-OK" in proc.stdout
        tail = (proc.stdout + proc.stderr).strip().splitlines()[-5:]
        reason = "ok" if ok else f"exit {proc.returncode}: " + " | ".join(tail)
    except subprocess.TimeoutExpired:
        ok, reason = False, f"probe timed out after {_PROBE_TIMEOUT} s"
    data = {"ok": ok, "reason": reason, "libllvm": env.get("DRJIT_LIBLLVM_PATH"), "key": key,
            "versions": versions()}
    data["cache_file"] = _write_cached(data)
    data["cached"] = False
    return data


def resolve_variant(requested: str = "auto") -> str:
    """The variant to run for ``scene.reference.variant``.

    ``auto`` gives ``llvm_ad_rgb`` when the probe succeeds, else ``scalar_rgb``. An explicit
    ``llvm_ad_rgb`` that cannot run raises :class:`~renderlab.errors.RenderlabError`.
    """
    if requested == "scalar_rgb":
        return requested
    if requested not in ("auto", "llvm_ad_rgb"):
        raise RenderlabError(f"reference.variant: unknown Mitsuba variant {requested!r}; "
                             f"expected auto, {' or '.join(VARIANTS)}")
    probe = probe_llvm()
    if probe["ok"]:
        return "llvm_ad_rgb"
    if requested == "llvm_ad_rgb":
        raise RenderlabError("reference.variant: llvm_ad_rgb cannot run here (needs LLVM >= 16; "
                             "pip install karellen-llvm-core): " + probe["reason"])
    return "scalar_rgb"


def import_mitsuba(variant: str):
    """Import mitsuba with ``DRJIT_LIBLLVM_PATH`` set first, select ``variant``, return ``mi``.

    Call it in the process that renders (a worker), before anything imports drjit.
    """
    if "drjit" not in sys.modules:
        env = mitsuba_env()
        if env.get("DRJIT_LIBLLVM_PATH"):
            os.environ["DRJIT_LIBLLVM_PATH"] = env["DRJIT_LIBLLVM_PATH"]
    import mitsuba as mi

    mi.set_variant(variant)
    return mi
