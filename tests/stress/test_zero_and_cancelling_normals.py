"""Zero-length and cancelling normals: smooth objects whose vertex-normal sums cancel
(a sheet with both windings sharing its vertices, a folded 'book'), vertices used only
by degenerate faces, and a bow-tie polygon whose polygon normal cancels.

Each renders finitely under every shading and visibility method; where the geometry is
one plane lit by a directional light and seen by an orthographic camera, the intensity
is the same everywhere, so every shading method must give the flat-shaded image within
``BOUND`` (float32 output: a few roundings, 1e-6).
"""

from __future__ import annotations

import numpy as np
import pytest

import renderlab
from tests.stress.common import (SHADE, VIS, assert_finite, measure, polygons, scene,
                                 with_render)

BOUND = 1e-6
ORTHO = {"type": "orthographic", "origin": [0.1, 0.2, 5], "target": [0.1, 0.2, 0],
         "height": 3}
DIRECTIONAL = [{"type": "ambient", "intensity": 0.1},
               {"type": "directional", "direction": [-0.2, -0.3, -1], "intensity": 0.9}]
SQUARE = np.array([[-1.0, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]])


def both_windings():
    """A smooth square whose two triangles appear with both windings: every vertex
    normal sum is exactly zero."""
    f = [[0, 1, 2], [0, 2, 3]]
    return polygons(SQUARE, f + [t[::-1] for t in f], smooth=True)


def degenerate_corner():
    """A smooth square plus a vertex (4) used only by zero-area faces."""
    v = np.vstack([SQUARE, [[0.0, 0.0, 0.0]]])
    return polygons(v, [[0, 1, 2], [0, 2, 3], [0, 4, 2], [4, 4, 1]], smooth=True)


def bow_tie():
    """One written-out polygon wound as a figure eight: its normal sum cancels."""
    v = [[-1.0, -1, 0], [1, 1, 0], [1, -1, 0], [-1, 1, 0]]
    return {"shape": {"type": "polygons", "vertices": v, "faces": [[0, 1, 2, 3]]},
            "material": "m", "smooth": True}


CASES = {"both-windings": both_windings, "degenerate-corner": degenerate_corner,
         "bow-tie": bow_tie}


@pytest.mark.parametrize("case", ["both-windings", "degenerate-corner", "bow-tie"])
def test_cancelling_normals_shade_like_flat(case):
    """Where vertex normals would point against their face (both-windings: -z faces on +z
    vertex normals; bow-tie: -z, -z, +z on a +z face) the build splits those corners
    (``normals.split_against_face``), so every smooth method lights the face as flat does."""
    sc = scene([CASES[case]()], width=24, height=24, camera=ORTHO, lights=DIRECTIONAL,
               backface_culling="off")
    flat = renderlab.render(with_render(sc, shading="flat"))
    assert_finite(flat)
    assert (flat.object_id == 0).any()
    worst = 0.0
    for shading in SHADE:
        r = renderlab.render(with_render(sc, shading=shading))
        assert_finite(r)
        assert np.array_equal(r.object_id, flat.object_id), shading
        seen = r.object_id == 0
        worst = max(worst, float(np.abs(r.image - flat.image)[seen].max()))
    measure(f"normals: {case}", f"every shading method within {worst:.2g} of flat "
                                f"(bound {BOUND:g}), no NaN")
    assert worst <= BOUND


def test_bow_tie_is_warned():
    """Its lobes cancel (zero net area) but its fan triangles are real: the build keeps
    them and says the polygon is not convex."""
    r = renderlab.render(scene([bow_tie()], width=8, height=8, camera=ORTHO))
    assert any("not convex" in w for w in r.stats["warnings"]), r.stats["warnings"]


@pytest.mark.parametrize("visibility", VIS)
def test_cancelling_normals_every_visibility_method(visibility):
    """Perspective, a point light and a sharp highlight, every method: finite."""
    sc = scene([both_windings(), degenerate_corner(), bow_tie()], width=24, height=24,
               lights=[{"type": "point", "position": [0.5, 0.5, 2], "intensity": 4.0}],
               materials={"m": {"kd": 0.6, "ks": 0.5, "shininess": 500}},
               backface_culling="off", visibility=visibility)
    for shading in SHADE:
        assert_finite(renderlab.render(with_render(sc, shading=shading)))
