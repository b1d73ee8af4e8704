"""Unit checks of the Sutherland-Hodgman clipper in homogeneous clip space."""

import numpy as np
import pytest

from renderlab.raster.clip import MAX_POLY, NCOMP, clip_polygon, clip_triangle, outcode
from tests.helpers import tol


def _tri(clip_pts):
    t = np.zeros((3, NCOMP))
    t[:, :4] = clip_pts
    t[:, 4:7] = np.eye(3)
    t[:, 7] = np.asarray(clip_pts)[:, 3]
    t[:, 8] = [0, 1, 2]
    return t


def test_near_plane_vertex_positions_and_barycentrics():
    # w = depth; near plane z = -w. One vertex outside (z < -w)
    tri = _tri([[0.0, 0.0, -2.0, 1.0], [1.0, 0.0, 3.0, 4.0], [0.0, 1.0, 3.0, 4.0]])
    out = np.empty((MAX_POLY, NCOMP))
    n = clip_triangle(tri, 16, 256.0, out)
    assert n == 4
    poly = out[:n]
    assert np.all(poly[:, 2] + poly[:, 3] >= -tol.f64)            # all inside the near plane
    np.testing.assert_allclose(poly[:, 4:7].sum(axis=1), 1.0)   # barycentrics sum to 1
    # each new vertex is the barycentric combination of the original ones
    np.testing.assert_allclose(poly[:, 4:7] @ tri[:, :4], poly[:, :4], atol=tol.f64)
    assert sorted(int(i) for i in poly[:, 8]) == [-1, -1, 1, 2]


def test_shared_edge_makes_bitwise_identical_vertex():
    # two triangles share the edge a-b crossing the near plane, used in opposite
    # directions: the clipper must make the very same intersection vertex for both
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = np.r_[rng.normal(size=3), 0.0]
        b = np.r_[rng.normal(size=3), 0.0]
        a[3], b[3] = rng.uniform(0.5, 3), rng.uniform(0.5, 3)
        a[2], b[2] = -a[3] - rng.uniform(0.01, 1), -b[3] + rng.uniform(0.01, 3)   # a out, b in
        c, d = b + [0.3, 0.2, 0.5, 0.1], b + [-0.4, 0.1, 0.4, 0.2]
        o1, o2 = np.empty((MAX_POLY, NCOMP)), np.empty((MAX_POLY, NCOMP))
        n1 = clip_triangle(_tri([a, b, c]), 16, 256.0, o1)
        n2 = clip_triangle(_tri([b, a, d]), 16, 256.0, o2)
        new1 = {tuple(r[:4]) for r in o1[:n1] if r[8] < 0}
        new2 = {tuple(r[:4]) for r in o2[:n2] if r[8] < 0}
        assert new1 & new2, "the a-b intersection differs between the two triangles"


def test_outside_everything_and_outcodes():
    assert outcode(0.0, 0.0, 0.0, 1.0, 256.0) == 0
    assert outcode(0.0, 0.0, -2.0, 1.0, 256.0) & 16             # in front of near
    assert outcode(0.0, 0.0, 2.0, 1.0, 256.0) & 32              # beyond far
    assert outcode(2.0, 0.0, 0.0, 1.0, 256.0) == 128            # right of viewport only
    assert outcode(300.0, 0.0, 0.0, 1.0, 256.0) == 2 | 128      # and of the guard band
    tri = _tri([[0, 0, -3.0, 1.0], [1, 0, -3.0, 1.0], [0, 1, -3.0, 1.0]])
    out = np.empty((MAX_POLY, NCOMP))
    assert clip_triangle(tri, 16, 256.0, out) == 0


@pytest.mark.parametrize("plane", range(6))
def test_inside_polygon_is_unchanged(plane):
    tri = _tri([[0.1, 0.2, 0.0, 1.0], [0.5, -0.3, 0.2, 1.0], [-0.2, 0.4, -0.1, 1.0]])
    src = np.zeros((MAX_POLY, NCOMP))
    src[:3] = tri
    dst = np.empty((MAX_POLY, NCOMP))
    assert clip_polygon(src, 3, plane, 256.0, dst) == 3
    assert np.array_equal(dst[:3], tri)
