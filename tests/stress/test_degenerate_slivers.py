"""Degenerate and sliver triangles (aspect ratio up to 1e6) under every visibility method.

A quad ABCD is cut along its diagonal AC; the half ABC is split again at a point P placed
a relative distance ``eps`` off AC, inside ABC: ABP, BCP and the sliver CAP (aspect
~1 / eps). Together they still tile the quad, so every sample inside it must be covered
exactly once (no crack along the shared edges, no double hit), by every method, with the
same triangle ids as the depth buffer. Zero-area faces (a repeated corner, three
collinear corners) cover nothing.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from renderlab.raster.rasterize import rasterize
from renderlab.raster.setup import prepare
from tests.helpers import look_at, mesh, pixel_ortho
from tests.stress.common import (DEPTH_METHODS, VIS, assert_fragments_finite, examples,
                                 ids_agree, measure, polygons, render_every_method,
                                 scene, visibility_every_method)

W = H = 32


def sliver_quad(corners, t, eps):
    """(vertices (5, 3), faces (4, 3)) of the quad ``corners`` (4, 3), counter-clockwise,
    cut into ACD, ABP, BCP and the sliver CAP with P = A + t (C - A) + eps |AC| n,
    n the in-plane unit normal of AC pointing towards B."""
    a, b, c, d = np.asarray(corners, float)
    ac = c - a
    plane_n = np.cross(b - a, d - a)
    side = np.cross(plane_n, ac)
    side /= np.linalg.norm(side)
    if np.dot(side, b - a) < 0:
        side = -side
    p = a + t * ac + eps * np.linalg.norm(ac) * side
    v = np.array([a, b, c, d, p])
    f = np.array([[0, 2, 3], [0, 1, 4], [1, 2, 4], [2, 0, 4]])
    return v, f


def coverage_count(geometry, camera):
    """(H, W, 1) int: how many of the geometry's triangles cover each sample (no depth
    test: the rasterizer's own inside rule, so shared edges count once)."""
    counts = np.zeros((camera.height, camera.width, 1), int)
    for i in range(geometry.n_faces):
        keep = np.zeros(geometry.n_faces, bool)
        keep[i] = True
        counts += rasterize(prepare(geometry, camera, keep, 1), depth_test=True).prim >= 0
    return counts


def check_tiles(v, f, camera):
    """The quad's pieces cover every sample of the quad once, under every method."""
    g = mesh(v, f, smooth=False)
    quad = mesh(v[:4], [[0, 1, 2], [0, 2, 3]], smooth=False)
    whole = coverage_count(quad, camera)[..., 0]
    pieces = coverage_count(g, camera)[..., 0]
    assert pieces.max() <= 1, "a sample inside two pieces (double hit on a shared edge)"
    assert np.array_equal(pieces, whole), (
        f"crack: {int(((whole == 1) & (pieces == 0)).sum())} samples of the quad uncovered, "
        f"{int(((whole == 0) & (pieces == 1)).sum())} outside it covered")
    bufs = visibility_every_method(g, camera)
    for m, fb in bufs.items():
        assert_fragments_finite(fb)
        assert np.array_equal(fb.prim[..., 0] >= 0, whole == 1), m
    assert ids_agree(bufs) == {m: 0 for m in DEPTH_METHODS}
    return int(whole.sum())


@examples(12)
@given(t=st.floats(0.05, 0.95), log_eps=st.floats(-6.5, -2.0),
       x0=st.floats(1.0, 6.0), y0=st.floats(1.0, 6.0),
       x1=st.floats(24.0, 31.0), y1=st.floats(24.0, 31.0), skew=st.floats(-3.0, 3.0))
def test_slivers_tile_without_cracks_orthographic(t, log_eps, x0, y0, x1, y1, skew):
    cam = pixel_ortho(W, H)
    corners = np.array([[x0 - 16, y0 - 16, 0.0], [x1 - 16, y0 - 16 + skew, 0.0],
                        [x1 - 16, y1 - 16, 0.0], [x0 - 16 + skew, y1 - 16, 0.0]])
    check_tiles(*sliver_quad(corners, t, 10.0 ** log_eps), cam)


@examples(8)
@given(t=st.floats(0.05, 0.95), log_eps=st.floats(-6.5, -2.0), tilt=st.floats(-0.6, 0.6))
def test_slivers_tile_without_cracks_perspective(t, log_eps, tilt):
    cam = look_at((0.3, 0.2, 4.0), (0.0, 0.0, 0.0), width=W, height=H, fov=40)
    corners = np.array([[-1.0, -1.0, -tilt], [1.0, -1.0, tilt], [1.0, 1.0, tilt],
                        [-1.0, 1.0, -tilt]])
    check_tiles(*sliver_quad(corners, t, 10.0 ** log_eps), cam)


def test_aspect_1e6_sliver_through_the_pipeline():
    """A sliver of aspect 1e6 in a scene file: every method renders it, finite, and the
    image is the quad's (the sliver's area is 1e-6 of it)."""
    corners = np.array([[-1.0, -1.0, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]])
    v, f = sliver_quad(corners, 0.37, 1e-6)
    sc = scene([polygons(v, f)])
    plain = render_every_method(scene([polygons(v[:4], [[0, 1, 2], [0, 2, 3]])]), ["zbuffer"])
    results = render_every_method(sc)
    cov = (plain["zbuffer"].object_id >= 0)
    for m, r in results.items():
        assert np.isfinite(r.image).all(), m
        assert np.array_equal(r.object_id >= 0, cov), m
        # one source polygon per face, all coplanar with the same normal: same colour
        assert np.abs(r.image - plain["zbuffer"].image).max() <= 1e-6, m
    measure("slivers", f"aspect 1e6 sliver in a tiled quad: covered {int(cov.sum())} "
                       f"pixels, identical under {len(results)} methods")


@pytest.mark.parametrize("faces", [
    [[0, 1, 1]],              # repeated corner
    [[0, 1, 2]],              # collinear (0, 1, 2 on a line)
    [[0, 0, 0]],              # a point
    [[0, 1, 2], [0, 1, 3]],   # collinear and a real triangle
], ids=["repeated", "collinear", "point", "mixed"])
def test_zero_area_faces_cover_nothing(faces):
    v = np.array([[-1.0, 0, 0], [0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    cam = look_at((0.1, 0.2, 4.0), (0.0, 0.3, 0.0), width=W, height=H)
    g = mesh(v, faces, smooth=False)
    bufs = visibility_every_method(g, cam)
    real = [i for i, tri in enumerate(faces) if tri == [0, 1, 3]]
    for m, fb in bufs.items():
        assert_fragments_finite(fb)
        ids = set(np.unique(fb.prim)) - {-1}
        assert ids <= set(real), (m, ids)
    assert ids_agree(bufs) == {m: 0 for m in DEPTH_METHODS}


def test_zero_area_faces_in_a_scene_file_render():
    """Degenerate faces in a polygons object: dropped at build, counted, every method
    renders the rest finitely."""
    v = np.array([[-1.0, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [0, 0, 0], [2, 2, 0]])
    f = [[0, 1, 2], [0, 2, 3], [0, 4, 2], [4, 4, 4], [0, 2, 5]]  # last three: collinear
    results = render_every_method(scene([polygons(v, f)]))
    for m, r in results.items():
        assert np.isfinite(r.image).all(), m
        assert r.stats["degenerate_faces_dropped"] == 3, (m, r.stats)
    ref = results["zbuffer"]
    for m in VIS:
        assert np.array_equal(results[m].object_id, ref.object_id), m
