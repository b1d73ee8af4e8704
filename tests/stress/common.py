"""What the stress tests share: strength (``STRESS``), every-method runners, the checks
every case makes (finite, crack-free, methods agree) and the measurement log that
``make stress`` prints.

Strength: the normal suite runs each case small (``examples(n)`` hypothesis examples,
small images); ``STRESS=1`` (``make stress``) runs ``STRESS_EXAMPLES`` (default 200)
examples and the large cases (4096x4096). Nothing here asserts a time.

float32 against float64: renderlab has no float32 arithmetic path to switch to. It
computes in float64 and stores float32 in two places, the FragmentBuffer's depth and
barycentrics and the output image; the cases bound exactly those against float64 truths
(depth: test_02, shading through float32 barycentrics: test_06) and measure what a
float32 depth test would change (test_05).
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import HealthCheck, settings

from renderlab.config.loader import scene_from_dict
from renderlab.registry import SHADING, VISIBILITY
from tests.helpers import STRESS  # make stress: full strength

#: hypothesis examples per property under ``make stress``.
STRESS_EXAMPLES = int(os.environ.get("STRESS_EXAMPLES", "200"))

#: Every visibility method, in registry order (the depth buffer is the reference).
VIS = VISIBILITY.names()
#: Every shading method.
SHADE = SHADING.names()
#: Methods that decide visibility by depth (backface_only draws every front face in
#: submission order, the painter without sorting: it agrees only where nothing overlaps).
DEPTH_METHODS = tuple(m for m in VIS if m != "backface_only")

#: Measurements the cases log for ``make stress``'s summary: [(case, text)].
MEASURED: list[tuple[str, str]] = []


def measure(case: str, text: str) -> None:
    """Record one measured figure for the summary (printed by conftest)."""
    MEASURED.append((case, text))


def examples(normal: int, full: int | None = None):
    """hypothesis settings: ``normal`` examples in the suite, ``STRESS_EXAMPLES`` under
    ``make stress`` (at most ``full`` for a costly property); no deadline, no example
    database (results must not depend on it)."""
    n = min(STRESS_EXAMPLES, full or STRESS_EXAMPLES) if STRESS else normal
    return settings(max_examples=n, deadline=None,
                    database=None, derandomize=not STRESS,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


def scene(objects, *, width=32, height=32, camera=None, lights=None, materials=None,
          **render):
    """A validated scene from plain dicts (``render`` keys go to ``render:``)."""
    d = {"name": "stress", "image": {"width": width, "height": height},
         "camera": camera or {"type": "perspective", "origin": [0, 0, 5],
                              "target": [0, 0, 0], "fov": 40},
         "materials": materials or {"m": {"kd": [0.7, 0.6, 0.5], "ks": 0.3,
                                          "shininess": 20}},
         "objects": objects,
         "lights": lights if lights is not None else [
             {"type": "ambient", "intensity": 0.1},
             {"type": "directional", "direction": [-0.3, -0.5, -1], "intensity": 0.9}],
         "render": render}
    return scene_from_dict(d)


def polygons(v, f, material="m", smooth=False, **extra):
    """A scene-file ``polygons`` object."""
    return dict({"shape": {"type": "polygons", "vertices": np.asarray(v, float).tolist(),
                           "faces": np.asarray(f, int).tolist()},
                 "material": material, "smooth": smooth}, **extra)


def with_render(sc, **render):
    """``sc`` with ``render`` fields replaced (visibility, shading, backface_culling...)."""
    return sc.model_copy(update={"render": sc.render.model_copy(update=render)})


def render_every_method(sc, methods=VIS, **render):
    """{method: Result} of ``sc`` rendered with each visibility method through the
    pipeline (the A-buffer without transparency runs its equivalent, per the plan)."""
    import renderlab

    return {m: renderlab.render(with_render(sc, visibility=m, **render)) for m in methods}


def visibility_every_method(geometry, camera, front_mask=None, samples=1, methods=VIS):
    """{method: FragmentBuffer} from calling each registered visibility method directly
    (so the A-buffer runs its own lists even without transparency)."""
    out = {}
    for m in methods:
        meth = VISIBILITY[m]
        kw = {"opacity": np.ones(geometry.n_faces)} if "face_opacity" in meth.needs else {}
        out[m] = meth(geometry, camera, front_mask, samples, **kw)
    return out


def assert_finite(result) -> None:
    """No NaN or Inf in a Result's image and alpha, nor in depth where something is seen."""
    assert np.isfinite(result.image).all(), "non-finite pixel"
    assert np.isfinite(result.alpha).all(), "non-finite alpha"
    seen = result.object_id >= 0
    assert np.isfinite(result.depth[seen]).all(), "non-finite depth on a covered pixel"
    assert not np.isnan(result.depth).any(), "NaN depth"


def assert_fragments_finite(fb) -> None:
    """A FragmentBuffer: finite depth and barycentrics wherever a triangle is seen."""
    seen = fb.prim >= 0
    assert np.isfinite(fb.depth[seen]).all(), "non-finite depth on a covered sample"
    assert np.isfinite(fb.bary[seen]).all(), "non-finite barycentrics on a covered sample"
    assert not np.isnan(fb.depth).any(), "NaN depth"


def ids_agree(buffers: dict, reference="zbuffer", methods=DEPTH_METHODS) -> dict:
    """{method: number of samples whose prim differs from the reference method's}."""
    ref = buffers[reference].prim
    return {m: int(np.count_nonzero(buffers[m].prim != ref)) for m in methods
            if m in buffers}


def f32_rel(a64, a32) -> float:
    """Largest |a32 - a64| / max(|a64|, tiny) over finite entries (0 for none)."""
    a64 = np.asarray(a64, np.float64)
    a32 = np.asarray(a32, np.float64)
    ok = np.isfinite(a64) & np.isfinite(a32)
    if not ok.any():
        return 0.0
    return float(np.max(np.abs(a32[ok] - a64[ok]) / np.maximum(np.abs(a64[ok]), 1e-300)))


def oracle_mismatch(result, margin=1e-6) -> int:
    """Samples where a Result's visible triangle differs from the float64 ray caster's
    (tests/helpers.py: raycast), leaving out samples within ``margin`` (barycentric) of
    an edge of the oracle's triangle, where either answer is right."""
    from tests.helpers import raycast

    fb = result.fragments
    prim, _, _, m = raycast(result.geometry, result.camera, fb.offsets)
    decided = np.abs(m) > margin
    return int(np.count_nonzero((fb.prim != prim) & decided))
