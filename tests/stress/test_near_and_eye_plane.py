"""Triangles crossing the near plane and the eye plane (clip w <= 0 at some corners).

The clipper must cut them at the near plane (homogeneous clipping, before the divide):
no NaN, no triangle inverted through the eye, no missing piece. Independent truth: the
float64 ray caster (depth in [near, far]); every method agrees with it away from the
oracle triangle's edges (barycentric margin 1e-6) and from the near plane (relative 1e-9),
and the depth methods agree with the depth buffer everywhere.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from tests.helpers import look_at, mesh, raycast
from tests.stress.common import (DEPTH_METHODS, VIS, assert_fragments_finite, examples,
                                 ids_agree, measure, visibility_every_method)

SIZE = 24


def check(geometry, camera):
    bufs = visibility_every_method(geometry, camera)
    prim, depth, _, margin = raycast(geometry, camera, bufs["zbuffer"].offsets)
    decided = (np.abs(margin) > 1e-6) & ~(np.abs(depth - camera.near) <= 1e-9 * camera.near)
    for m, fb in bufs.items():
        assert_fragments_finite(fb)
        if m in DEPTH_METHODS:
            bad = int(np.count_nonzero((fb.prim != prim) & decided))
            assert bad == 0, f"{m}: {bad} samples differ from the ray caster"
    assert ids_agree(bufs) == {m: 0 for m in DEPTH_METHODS}
    return bufs, prim


def test_ground_plane_through_the_eye():
    """A ground quad from 50 in front to 50 behind the eye (two corners at w < 0)."""
    v = np.array([[-50.0, -1, -50], [50, -1, -50], [50, -1, 50], [-50, -1, 50]])
    cam = look_at((0.0, 0.0, 0.0), (0.0, -0.4, -1.0), width=SIZE, height=SIZE, near=0.1)
    bufs, prim = check(mesh(v, [[0, 1, 2], [0, 2, 3]], smooth=False), cam)
    assert (prim[SIZE // 2:] >= 0).all()


def test_wall_through_the_near_plane():
    """A wall the camera is half through: corners at w < 0, between 0 and near, beyond."""
    v = np.array([[-3.0, -3, 2], [3, -3, -4], [3, 3, -4], [-3, 3, 2]])
    cam = look_at((0.0, 0.0, 0.0), (0.2, 0.1, -1.0), width=SIZE, height=SIZE, near=0.5)
    check(mesh(v, [[0, 1, 2], [0, 2, 3]], smooth=False), cam)


def test_triangle_with_a_corner_exactly_on_the_eye_plane():
    """w = 0 exactly at one corner (the eye plane), w = near exactly at another."""
    v = np.array([[1.0, 0.5, 0.0], [-1.0, -0.5, -0.1], [0.3, 1.0, -5.0]])
    cam = look_at((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), width=SIZE, height=SIZE, near=0.1)
    check(mesh(v, [[0, 1, 2]], smooth=False), cam)


coord = st.floats(-4.0, 4.0, allow_nan=False)


@examples(15)
@given(pts=st.lists(st.tuples(coord, coord, st.floats(-3.0, 6.0)), min_size=6, max_size=12),
       near=st.sampled_from([1e-3, 0.1, 1.0]))
def test_random_triangles_around_the_eye(pts, near):
    """Triangles with corners in front of, between, and behind the eye (view -z):
    z > 0 is behind the eye."""
    n = len(pts) // 3 * 3
    v = np.array(pts[:n], float)
    cam = look_at((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), width=SIZE, height=SIZE, near=near)
    check(mesh(v, np.arange(n).reshape(-1, 3), smooth=False), cam)


def test_summary():
    measure("near / eye plane", "triangles with w <= 0 corners: ids equal the float64 ray "
                                "caster (away from edges and the near plane) under every "
                                "depth method")


def test_shading_through_the_near_plane():
    """The same ground quad through the pipeline, smooth, every shading method with a
    point light right beside the eye and a sharp highlight: finite everywhere (the
    barycentrics of clipped pieces stay in the original triangle)."""
    import renderlab
    from tests.stress.common import SHADE, assert_finite, polygons, scene, with_render

    v = [[-50.0, -1, -50], [50, -1, -50], [50, -1, 50], [-50, -1, 50]]
    sc = scene([polygons(v, [[0, 1, 2], [0, 2, 3]], smooth=True)], width=SIZE, height=SIZE,
               camera={"type": "perspective", "origin": [0, 0, 0], "target": [0, -0.4, -1],
                       "near": 0.1, "far": 200},
               lights=[{"type": "point", "position": [0.05, -0.5, 0], "intensity": 2.0}],
               materials={"m": {"kd": 0.6, "ks": 0.4, "shininess": 1e4}})
    for shading in SHADE:
        for vis in VIS:
            r = renderlab.render(with_render(sc, shading=shading, visibility=vis))
            assert_finite(r)
            if vis in DEPTH_METHODS:  # backface_only drops this quad: its back is seen
                assert (r.object_id[SIZE // 2:] == 0).all(), (shading, vis)
