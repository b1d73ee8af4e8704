"""Depth sorting (painter's algorithm): equal to the depth buffer, the course's failure cases
(cyclic overlap, interpenetration) with and without splitting, split-piece attributes."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from renderlab.raster.triangles import triangle_list
from renderlab.visibility.backface import front_facing
from renderlab.visibility.depth_sort import depth_sort
from renderlab.visibility.depth_sort.kernel import _records, _split
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import (CONFIGS, ROOT, config_view, cube, examples_in_suite,
                           interpenetrating_pair, look_at, mesh, stack, tol)

CONFIGS = CONFIGS + [ROOT / "configs/bench/sphere-20k.yaml"]
STAT_KEYS = ("comparisons", "reorders", "splits", "unresolved", "pieces", "passed_depth",
             "passed_x", "passed_y", "passed_behind", "passed_front", "passed_projection")


def _check_equal(g, cam, front_mask=None, samples=1, split=True):
    a = depth_sort(g, cam, front_mask, samples, split=split)
    b = zbuffer(g, cam, front_mask, samples)
    bad = np.argwhere(a.prim != b.prim)
    assert len(bad) == 0, f"{len(bad)} samples differ, first {bad[:5].tolist()}"
    if a.stats["splits"] == 0:
        # same triangles, same winners: fragments_from_ids gives the depth buffer's bits
        np.testing.assert_array_equal(a.depth, b.depth)
        np.testing.assert_array_equal(a.bary[a.prim >= 0], b.bary[b.prim >= 0])
    else:
        _close_fragments(a, b, a.prim >= 0)
    assert a.stats["method"] == "depth_sort"
    assert all(k in a.stats for k in STAT_KEYS)
    assert not a.stats["guard_hit"]
    return a


def _close_fragments(a, b, where):
    """Depth and barycentrics of pieces agree with the unsplit face's (``tol.split_piece``)."""
    np.testing.assert_allclose(a.depth[where], b.depth[where], rtol=tol.split_piece)
    np.testing.assert_allclose(a.bary[where], b.bary[where], rtol=tol.split_piece,
                               atol=tol.split_piece)


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
@pytest.mark.parametrize("samples", [1, 4])
def test_configs_equal_zbuffer(path, samples):
    w, h = 96, 72
    _, g, cam = config_view(path, w, h, "render.visibility=zbuffer")
    a = _check_equal(g, cam, None, samples)
    assert a.stats["comparisons"] > 0 or len(g.faces) < 2
    _check_equal(g, cam, front_facing(g, cam), samples)


# ---------------------------------------------------------------- random scenes

def _rotation(a, b, c):
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _cubes(cells, sizes, angles):
    """Disjoint rotated cubes: centres on a 1.5-spaced grid, half-size <= 0.4 (bounding
    spheres of radius <= 0.7 never meet), so nothing interpenetrates."""
    return mesh(*stack(*[cube(1.5 * (np.array(cell, float) - 1.0), s, _rotation(*ang))
                         for cell, s, ang in zip(cells, sizes, angles)]))


_cell = st.tuples(st.integers(0, 2), st.integers(0, 2), st.integers(0, 1))
_angle = st.tuples(*[st.floats(0, 2 * np.pi)] * 3)


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(cells=st.lists(_cell, min_size=2, max_size=6, unique=True),
       data=st.data(), cull=st.booleans(), samples=st.sampled_from([1, 4]))
def test_random_cubes_equal_zbuffer(cells, data, cull, samples):
    n = len(cells)
    sizes = data.draw(st.lists(st.floats(0.15, 0.4), min_size=n, max_size=n))
    angles = data.draw(st.lists(_angle, min_size=n, max_size=n))
    eye = data.draw(st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(5, 7)))
    g = _cubes(cells, sizes, angles)
    cam = look_at(eye, (0, 0, 0), fov=55, width=80, height=64)
    fm = front_facing(g, cam) if cull else None
    _check_equal(g, cam, fm, samples)
    _check_equal(g, cam, fm, samples, split=False)  # no cycles among disjoint cubes here


_pt = st.tuples(st.floats(-2, 2), st.floats(-2, 2))


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(tris=st.lists(st.tuples(_pt, _pt, _pt), min_size=2, max_size=10),
       depths=st.data())
def test_random_parallel_triangles_no_split_needed(tris, depths):
    # triangles parallel to the image plane at distinct depths: no cycle is possible, so
    # even the unsplit method is exact (and the order is reversed often: submission order
    # is random, the sort decides)
    n = len(tris)
    z = depths.draw(st.lists(st.integers(-30, 10), min_size=n, max_size=n, unique=True))
    v = np.array([[p[0], p[1], zk * 0.1] for t, zk in zip(tris, z) for p in t])
    g = mesh(v, np.arange(3 * n).reshape(n, 3))
    cam = look_at((0.2, -0.1, 6.0), (0, 0, 0), fov=50, width=64, height=64)
    _check_equal(g, cam, None, 1, split=False)
    _check_equal(g, cam, None, 1, split=True)


def _near_ties_only(a, b, rel=tol.f32, max_count=3):
    """Samples where the methods disagree must be near-ties of the two winners' depths
    (within round-off of an intersection line, where a split line and the depth
    comparison round differently); there may only be a few of them."""
    bad = (a.prim != b.prim)
    assert bad.sum() <= max_count, bad.sum()
    assert np.all((a.prim[bad] >= 0) & (b.prim[bad] >= 0))
    np.testing.assert_allclose(a.depth[bad], b.depth[bad], rtol=rel)
    return bad


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(pts=st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2)),
                    min_size=6, max_size=27), samples=st.sampled_from([1, 4]))
# found by hypothesis: a false cycle after a split (moved flags kept across it) painted a
# piece of face 1 before face 0, behind it (also in test_depth_sort_cycles_and_ties)
@example(pts=[(0.5, 0.0, -1.5), (-0.5, 1.0, 0.0), (0.0, 0.375, 0.0), (1.0, 0.0, 0.0),
              (0.0, 2.0, -1.0), (-1.0, 0.0, 1.0), (0.0, 0.0, -1.25), (0.0, 2.0, 0.0),
              (-1.0, 0.0, -1.0)], samples=1)
# coincident faces: the first submitted wins, as in the depth buffer
@example(pts=[(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)] * 2, samples=1)
def test_random_interpenetrating_triangles_split_equals_zbuffer(pts, samples):
    n = len(pts) // 3
    v = np.array(pts[:3 * n], float)
    g = mesh(v, np.arange(3 * n).reshape(n, 3))
    cam = look_at((0.3, 0.4, 7.0), (0, 0, 0), fov=50, width=64, height=48)
    a = depth_sort(g, cam, None, samples, split=True)
    b = zbuffer(g, cam, None, samples)
    bad = _near_ties_only(a, b)
    assert not a.stats["guard_hit"]
    _close_fragments(a, b, (a.prim >= 0) & ~bad)


# ---------------------------------------------------------------- the course's failure cases

def _interpenetrating():
    t1, t2 = interpenetrating_pair()
    return mesh(np.vstack([t1, t2]), [[0, 1, 2], [3, 4, 5]]), t1, t2


@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
@pytest.mark.parametrize("samples", [1, 4])
def test_interpenetrating_pair(kind, samples):
    g, t1, t2 = _interpenetrating()
    cam = look_at((0.3, 0.2, 6.0), (0, 0, 0), fov=50, width=96, height=80, kind=kind,
                  ortho_height=5.0)
    b = zbuffer(g, cam, None, samples)
    naive = depth_sort(g, cam, None, samples, split=False)
    # the unsplit method paints one whole triangle over the other: wrong on one side of
    # the intersection line, hundreds of samples
    assert (naive.prim != b.prim).sum() > 200 * samples
    assert naive.stats["unresolved"] >= 1 and naive.stats["splits"] == 0
    a = depth_sort(g, cam, None, samples, split=True)
    assert a.stats["splits"] >= 1 and a.stats["unresolved"] == 0
    # with splitting the only possible differences are within a pixel of the intersection
    # line (the split edge and the depth test round differently there); in practice none
    bad = a.prim != b.prim
    n1, n2 = np.cross(t1[1] - t1[0], t1[2] - t1[0]), np.cross(t2[1] - t2[0], t2[2] - t2[0])
    u = np.cross(n1, n2)
    p0 = np.linalg.solve(np.array([n1, n2, u]), np.array([n1 @ t1[0], n2 @ t2[0], 0.0]))
    (ax, ay), (bx, by) = cam.to_raster(np.array([p0 - 5 * u, p0 + 5 * u]))[:, :2]
    jj, ii = np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5)
    dist = np.abs((bx - ax) * (ii - ay) - (by - ay) * (jj - ax)) / np.hypot(bx - ax, by - ay)
    assert bad.sum() <= 4
    assert np.all(dist[bad.any(axis=2)] < 1.0)
    # split pieces keep the face's perspective-correct depth and barycentrics
    ok = (a.prim >= 0) & ~bad
    assert ok.sum() > 1500 * samples
    _close_fragments(a, b, ok)
    assert set(np.unique(a.prim[a.prim >= 0])) == {0, 1}


def _pinwheel():
    """Three thin triangles in a cycle: each lies over the next near one end and under the
    previous near the other; no two intersect (at every crossing the heights differ by
    about 0.6 world units). Camera looks down -z: larger z is nearer."""
    ang = np.radians([90.0, 210.0, 330.0])
    V = 1.5 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    verts = []
    for k in range(3):
        a, b = V[k], V[(k + 1) % 3]
        d = (b - a) / np.linalg.norm(b - a)
        nrm = np.array([-d[1], d[0]])
        start, end = a - 0.6 * (b - a) * 0.5, b + 0.6 * (b - a) * 0.5
        verts += [(*(start + 0.35 * nrm), 0.0), (*(start - 0.35 * nrm), 0.0),
                  (*(end + 0.2 * nrm), 1.0)]
    return mesh(np.array(verts), np.arange(9).reshape(3, 3))


@pytest.mark.parametrize("samples", [1, 4])
def test_cyclic_overlap(samples):
    g = _pinwheel()
    cam = look_at((0.1, 0.2, 8.0), (0, 0, 0), fov=45, width=96, height=96)
    b = zbuffer(g, cam, None, samples)
    # every pair overlaps on screen and each triangle is visible
    assert set(np.unique(b.prim[b.prim >= 0])) == {0, 1, 2}
    naive = depth_sort(g, cam, None, samples, split=False)
    assert naive.stats["reorders"] >= 1 and naive.stats["unresolved"] >= 1
    # no order of whole triangles is right: one of the three crossings (its whole overlap,
    # ~25 pixels here) is painted the wrong way round
    assert (naive.prim != b.prim).sum() > 15 * samples
    a = _check_equal(g, cam, None, samples, split=True)
    assert a.stats["splits"] >= 1 and a.stats["unresolved"] == 0


def test_split_piece_corners_are_perspective_correct():
    # split one triangle by a screen line; every new corner's barycentrics in the original
    # face give a world point that projects to the corner and has the corner's depth
    v = np.array([[-1.0, -0.8, -3.0], [1.2, -0.5, 1.5], [0.1, 1.0, -0.5]])
    g = mesh(v, [[0, 1, 2]])
    cam = look_at((0.2, 0.1, 5.0), (0, 0, 0), fov=60, width=80, height=60)
    tris = triangle_list(g, cam)
    T = np.zeros((8, 24))
    T[:1] = _records(tris)
    face = np.zeros(8, np.int32)
    x = T[0, [0, 2, 4]]
    s = x - 0.5 * (x.min() + x.max())          # a vertical line through the middle
    m = _split(T, face, 0, s, np.full(3, tol.split_line), 1)
    assert m == 3
    naive_off = 0.0
    xy0 = T[0, :6].reshape(3, 2)
    for t in range(1, 1 + m):
        for k in range(3):
            bary = T[t, 15 + 3 * k:18 + 3 * k]
            assert bary.sum() == pytest.approx(1.0)
            world = bary @ v
            r = cam.to_raster(world[None])[0]
            np.testing.assert_allclose(r[:2], T[t, 2 * k:2 * k + 2], atol=tol.f64_loose)
            np.testing.assert_allclose(T[t, 12 + k], r[2], rtol=tol.f64)   # view depth
            # screen-space barycentrics of the corner: what a screen-linear split would store
            sb = np.linalg.solve(np.vstack([xy0.T, np.ones(3)]),
                                 np.array([*T[t, 2 * k:2 * k + 2], 1.0]))
            naive_off = max(naive_off, np.abs(sb - bary).max())
    # the perspective correction matters here: the test above can tell the two apart
    assert naive_off > 1e-2
