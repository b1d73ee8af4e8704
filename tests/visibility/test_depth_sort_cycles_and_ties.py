"""Depth sorting equals the depth buffer on hard cases of cycles and ties: no false cycle
after a split, coincident triangles (the first submitted wins), a cycle broken at another
link of its chain, pieces that touch at a corner (the camera of
``test_depth_sort.test_random_interpenetrating_triangles_split_equals_zbuffer``)."""

import numpy as np
import pytest

from renderlab.visibility.depth_sort import depth_sort
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import look_at, mesh, tol


def _render(tris, samples):
    v = np.array(tris, float).reshape(-1, 3)
    g = mesh(v, np.arange(len(v)).reshape(-1, 3))
    cam = look_at((0.3, 0.4, 7.0), (0, 0, 0), fov=50, width=64, height=48)
    a = depth_sort(g, cam, None, samples, split=True)
    b = zbuffer(g, cam, None, samples)
    assert not a.stats["guard_hit"]
    return a, b


def _near_ties_only(a, b, rel=tol.f32, max_count=3):
    """The rule of ``test_depth_sort``'s helper: the methods may disagree only at a few samples
    where the two winners' depths tie (round-off at an intersection line)."""
    bad = a.prim != b.prim
    assert bad.sum() <= max_count, bad.sum()
    assert np.all((a.prim[bad] >= 0) & (b.prim[bad] >= 0))
    np.testing.assert_allclose(a.depth[bad], b.depth[bad], rtol=rel)
    np.testing.assert_allclose(a.depth[~bad], b.depth[~bad], rtol=tol.split_piece)


def test_no_false_cycle_after_a_split():
    # Triangle 0 is moved ahead of 2, 2 is split by 0's plane and the pieces put on top of
    # 0; 0 then still counted as moved, so a piece of 1 that may not precede 0 (0 lies
    # wholly behind it) was taken for a cycle that no split can break, and painted before
    # 0: two samples showed 0 (view depth ~7.07, 7.23) instead of 1 (~6.82, 6.79).
    tris = [[(0.5, 0.0, -1.5), (-0.5, 1.0, 0.0), (0.0, 0.375, 0.0)],
            [(1.0, 0.0, 0.0), (0.0, 2.0, -1.0), (-1.0, 0.0, 1.0)],
            [(0.0, 0.0, -1.25), (0.0, 2.0, 0.0), (-1.0, 0.0, -1.0)]]
    a, b = _render(tris, 1)
    _near_ties_only(a, b)
    assert a.stats["unresolved"] == 0 and a.stats["splits"] >= 1


@pytest.mark.parametrize("samples", [1, 4])
def test_coincident_triangles_first_submitted_wins(samples):
    # equal depths at every sample: the depth buffer keeps the first submitted face
    t = [(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]
    a, b = _render([t, t], samples)
    assert np.array_equal(a.prim, b.prim)
    assert set(np.unique(a.prim)) == {-1, 0}


def test_coincident_triangles_among_intersecting_ones():
    # faces 2, 3 and 1, 5 coincide; the others cut them, so their pieces reach the list in
    # an order the sort does not decide: the tie rule must hold in the comparison itself
    # (1160 of 4 x 3072 samples showed the later face before)
    tris = [[(1.5, -0.5, -1.5), (1.5, 0.5, -1.5), (-1.5, -0.0, -1.5)],
            [(0.5, 0.5, -2.0), (1.0, 1.0, 1.5), (0.5, 1.0, -1.5)],
            [(-2.0, -1.5, 2.0), (0.5, 2.0, -0.5), (1.0, -1.5, -1.5)],
            [(-2.0, -1.5, 2.0), (0.5, 2.0, -0.5), (1.0, -1.5, -1.5)],
            [(-1.0, 0.0, 0.0), (-0.0, -0.5, 0.5), (2.0, -0.0, 1.5)],
            [(0.5, 0.5, -2.0), (1.0, 1.0, 1.5), (0.5, 1.0, -1.5)]]
    a, b = _render(tris, 4)
    _near_ties_only(a, b)
    assert a.stats["splits"] >= 1
    assert not np.isin(a.prim, [3, 5]).any()


def test_cycle_broken_at_another_link():
    # a cycle of five is closed by two pieces (of faces 2 and 3) with the same corners on
    # screen: neither plane crosses the other and no edge line cuts either, so the split is
    # made at another link of the chain of moved triangles (else: one cycle unresolved)
    tris = [[(1.5, 1.5, 0.5), (0.5, -1.0, -1.0), (0.5, -1.5, 0.5)],
            [(1.5, 1.0, -1.0), (1.5, 1.0, -1.0), (-1.0, 1.5, 1.0)],
            [(-1.5, -1.0, 0.0), (0.5, 1.5, -1.0), (1.0, -0.5, 1.0)],
            [(1.0, -1.0, -1.0), (0.5, 1.5, -0.5), (1.0, -1.5, 1.0)],
            [(1.5, -0.5, -1.5), (-0.5, -0.5, -0.5), (1.5, -0.0, 1.5)],
            [(1.0, 1.0, 1.0), (1.5, 1.5, 1.0), (-0.5, 0.0, -1.5)]]
    a, b = _render(tris, 1)
    _near_ties_only(a, b)
    assert a.stats["unresolved"] == 0 and a.stats["splits"] >= 1


def test_pieces_touching_at_a_corner_are_separate():
    # three interpenetrating triangles: pieces of different splits meet at the point where
    # the three planes cross, each computing it with its own round-off (~1e-14 pixel); the
    # projection test must not take that for an overlap (a cycle no split can break)
    tris = [[(0.30676450329625937, 0.12072977918607361, -0.29378888052176183),
             (-0.09468909558645561, -0.33729146482443934, 0.013463330350847976),
             (0.08601912581078514, 0.26553306224804996, -0.5107002588933313)],
            [(-0.25641912124669575, -0.3082475064283539, -0.36238854399445747),
             (0.5213765835776811, 0.24163747321484483, -0.5182417386722633),
             (0.11537590484806251, 0.15300521315280488, 0.3226228317369987)],
            [(0.31420210548298705, 0.291741599550092, -0.538052265577881),
             (-0.08036114856858598, -0.2665992451787412, 0.22605454302712133),
             (0.241115945460415, -0.560293406538515, 0.26002222320987894)]]
    a, b = _render(tris, 4)
    _near_ties_only(a, b)
    assert a.stats["unresolved"] == 0 and a.stats["splits"] >= 1
