"""Loading cached kernels without numba's full compiler set-up (``renderlab._jit.
light_cache_loads``) changes nothing but memory and time: every method renders the same
bytes with it on and off, each in a fresh process, and with it on a process that only
loads cached kernels never initializes numba's registries."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# One fresh process: render every visibility x shading method (and the A-buffer with
# sub-samples) on a small scene; print image hashes, numba's compile misses and whether
# its target context was refreshed (the builtin registry installed).
_CHILD = r"""
import hashlib, json, sys
import renderlab
from renderlab.registry import SHADING, VISIBILITY
out = {"hashes": []}
for vis in sorted(VISIBILITY.names()):
    for sh in sorted(SHADING.names()):
        over = [f"render.visibility={vis}", f"render.shading={sh}",
                "image.width=40", "image.height=32"]
        if vis == "abuffer":
            over.append("render.samples=4")
        r = renderlab.render(renderlab.load_scene(sys.argv[1], over))
        out["hashes"].append([vis, sh, hashlib.sha256(r.image.tobytes() + r.depth.tobytes()
                                                      + r.object_id.tobytes()).hexdigest()])
from numba.core.base import BaseContext
from numba.core.imputils import builtin_registry
from numba.core.registry import CPUDispatcher, cpu_target
misses = 0
for mod in list(sys.modules.values()):
    if getattr(mod, "__name__", "").startswith("renderlab"):
        for v in vars(mod).values():
            if isinstance(v, CPUDispatcher):
                misses += sum(v.stats.cache_misses.values())
out["misses"] = misses
out["refreshed"] = builtin_registry in cpu_target.target_context._registries
from numba.core.caching import Cache
out["active"] = getattr(Cache.load_overload, "_renderlab_light", False)
print(json.dumps(out))
"""


def _run(light: str) -> dict:
    env = dict(os.environ, RENDERLAB_NUMBA_LIGHT_LOAD=light)
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(ROOT / "configs/spheres-shading.yaml")],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def runs():
    _run("1")  # compiles and caches anything missing, so the runs below only load
    return {"light": _run("1"), "full": _run("0")}


def test_light_loading_renders_the_same_bytes_for_every_method(runs):
    light, full = runs["light"]["hashes"], runs["full"]["hashes"]
    assert len(light) >= 6 * 4
    assert light == full


def test_light_loading_skips_numbas_registry_refresh(runs):
    if runs["light"]["misses"]:
        pytest.skip("numba had to compile (cache not writable?): the compiler refreshes "
                    "its context itself, so the skip cannot be seen")
    assert runs["light"]["refreshed"] is False
    assert runs["full"]["refreshed"] is True


def test_the_environment_turns_light_loading_off(runs):
    assert runs["light"]["active"] is True
    assert runs["full"]["active"] is False
