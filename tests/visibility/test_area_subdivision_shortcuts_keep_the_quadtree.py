"""Area subdivision's compiled shortcuts keep every relation, and so the quadtree, the
plain definitions give.

* the classifier evaluates two corners per edge (the largest and smallest of the monotone
  edge function): equal to a count of the area's four extreme samples inside each edge,
  written here in Python on the same edge functions;
* the four children of an area are classified in one pass with shared edge products
  (``split``): equal to ``classify`` of each child;
* the top levels are visited breadth first with parallel classification: equal to a single
  depth-first descent of the whole image from the root list (``subdivide_area``), on ids,
  counters and the recorded quadtree;
* inside ``subdivide_area``, children are visited as their lists are made, surfaces
  surrounding a parent are carried to its children unclassified, 2 x 2 areas with one
  sample are split by their samples and the obscuring test is only tried where a surface
  surrounds the area: equal to a plain recursive walk written here (every candidate
  classified with ``classify`` against every child, every area's stopping tests run
  alone by ``subdivide_area`` told not to subdivide), on ids, counters and the recorded
  quadtree.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.raster.samples import sample_offsets
from renderlab.raster.triangles import triangle_list
from renderlab.visibility.area_subdivision import STOP_CONDITIONS, area_subdivision
from renderlab.visibility.area_subdivision import kernel as asd
from tests.helpers import examples_in_suite, look_at, mesh, pixel_ortho, raster_square, stack


def _edge_in(E, TL, t, k, px, py):
    e = E[t, k, 0] * (py - E[t, k, 3]) - E[t, k, 1] * (px - E[t, k, 2])
    return e > 0.0 or (e == 0.0 and TL[t, k])


def _classify_four_corners(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1):
    """The relation by counting the area's extreme samples inside each edge (0: separated
    by that edge; 4 on every edge: surrounding if the sample box holds the area)."""
    bi0, bi1, bj0, bj1 = box[t]
    if bj1 < j0 or bj0 > j1 or bi1 < i0 or bi0 > i1:
        return asd.OUTSIDE
    allin = True
    for k in range(3):
        c = sum(_edge_in(E, TL, t, k, x, y) for x in (cx0, cx1) for y in (cy0, cy1))
        if c == 0:
            return asd.OUTSIDE
        allin &= c == 4
    if allin and bi0 <= i0 and bi1 >= i1 and bj0 <= j0 and bj1 >= j1:
        return asd.SURROUNDING
    if bi0 >= i0 and bi1 <= i1 and bj0 >= j0 and bj1 <= j1:
        return asd.INSIDE
    return asd.OVERLAPPING


def _set_up(tris, samples, w=32, h=32):
    """The kernel's tables of the triangles on a w x h image: (m, offsets, E, TL, box,
    valid)."""
    xy = np.array(tris, np.float64).reshape(-1, 3, 2)
    off = np.ascontiguousarray(sample_offsets(samples), np.float64)
    m = len(xy)
    E, TL, _, _, box, _, _, _, valid = asd.tables(xy, np.zeros((m, 3)), off, w, h)
    return m, off, E, TL, box, valid


_C = st.one_of(st.floats(-6.0, 40.0), st.sampled_from([k / 2.0 for k in range(-4, 76)]))


@settings(max_examples=examples_in_suite(60), deadline=None)
@given(st.lists(st.tuples(*[_C] * 6), min_size=1, max_size=8),
       st.tuples(*[st.integers(0, 31)] * 4), st.sampled_from([1, 4, 16]))
def test_two_corner_classifier_equals_four_corner_count(tris, area, samples):
    m, off, E, TL, box, valid = _set_up(tris, samples)
    i0, i1 = sorted(area[:2])
    j0, j1 = sorted(area[2:])
    got = np.zeros(m, np.int8)
    asd.relations(E, TL, box, valid, off, i0, i1, j0, j1, got)
    cx0, cx1 = j0 + off[:, 0].min(), j1 + off[:, 0].max()
    cy0, cy1 = i0 + off[:, 1].min(), i1 + off[:, 1].max()
    want = [_classify_four_corners(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1)
            if valid[t] else asd.OUTSIDE for t in range(m)]
    assert got.tolist() == want
    if samples == 1 and i0 == i1 and j0 == j1:       # a pixel sees its sample only
        assert set(want) <= {asd.OUTSIDE, asd.SURROUNDING}


def _check_children(E, TL, box, valid, off, i0, i1, j0, j1):
    """``split`` of every triangle not outside the area, by the four children at once (and
    by their samples where they are one-sample pixels), against ``classify`` of each
    child."""
    m = E.shape[0]
    parent = np.zeros(m, np.int8)
    asd.relations(E, TL, box, valid, off, i0, i1, j0, j1, parent)
    oxmin, oxmax, oymin, oymax = asd._offset_bounds(off)
    im, jm = (i0 + i1) // 2, (j0 + j1) // 2
    xs = (j0 + oxmin, jm + oxmax, jm + 1 + oxmin, j1 + oxmax)
    ys = (i0 + oymin, im + oymax, im + 1 + oymin, i1 + oymax)
    rects = [asd.child_rect(c, i0, i1, j0, j1) for c in range(4)]
    present = [c for c, (a0, a1, b0, b1) in enumerate(rects) if a0 <= a1 and b0 <= b1]
    pixels = len(off) == 1 and i1 - i0 <= 1 and j1 - j0 <= 1    # children: one-sample pixels
    for t in np.flatnonzero(parent != asd.OUTSIDE):
        want = [int(asd.classify(E, TL, box, t, a0, a1, b0, b1, b0 + oxmin, b1 + oxmax,
                                  a0 + oymin, a1 + oymax))
                for a0, a1, b0, b1 in (rects[c] for c in present)]
        for pix in (False, True) if pixels else (False,):
            got = asd.split(E, TL, box, t, parent[t], i0, i1, j0, j1, im, jm, xs, ys, pix)
            assert [int(got[c]) for c in present] == want, (t, (i0, i1, j0, j1), pix)


@settings(max_examples=examples_in_suite(60), deadline=None)
@given(st.lists(st.tuples(*[_C] * 6), min_size=1, max_size=8),
       st.tuples(*[st.integers(0, 31)] * 4), st.sampled_from([1, 4, 16]))
def test_four_children_at_once_equal_classify_per_child(tris, area, samples):
    _, off, E, TL, box, valid = _set_up(tris, samples)
    i0, i1 = sorted(area[:2])
    j0, j1 = sorted(area[2:])
    _check_children(E, TL, box, valid, off, i0, i1, j0, j1)
    # and the small areas at its corner: 2 x 2, 2 x 1, 1 x 2 (pixel children)
    for di, dj in ((1, 1), (1, 0), (0, 1)):
        _check_children(E, TL, box, valid, off, i0, min(i0 + di, 31), j0, min(j0 + dj, 31))


def _root_list(tris):
    """The kernel's tables and the whole image's candidate list."""
    tables = asd.prepare(tris)
    E, TL, _, _, box, _, _, _, valid = tables
    rel = np.zeros(len(tris), np.int8)
    asd.relations(E, TL, box, valid, tris.offsets, 0, tris.height - 1, 0, tris.width - 1,
                  rel)
    return tables, asd.candidates(rel)


def _outputs(tris, record=True):
    h, w, s = tris.height, tris.width, len(tris.offsets)
    shape = (h, w) if record else (0, 0)
    return (np.full((h, w, s), -1, np.int32), np.zeros(6, np.int64),
            np.full(shape, -1, np.int32), np.full(shape, -1, np.int8))


def _plain_walk(tris):
    """ids, counters and record of Warnock's subdivision written plainly: a recursive
    walk from the whole image, every candidate classified against every child by
    ``classify`` (none carried down), every area's stopping tests run alone
    (``subdivide_area`` told not to subdivide)."""
    (E, TL, inva, z, box, plane, zmin, zerr, _), (root_t, root_r) = _root_list(tris)
    off = tris.offsets
    ob = asd._offset_bounds(off)
    ids, counters, leaf_at, leaf_cond = _outputs(tris)

    def walk(i0, i1, j0, j1, cand_t, cand_r):
        pool_t = np.ascontiguousarray(cand_t, np.int32)
        pool_r = np.ascontiguousarray(cand_r, np.int8)
        if asd.subdivide_area(E, TL, inva, z, box, plane, zmin, zerr, off, i0, i1, j0, j1,
                              pool_t, pool_r, False, ids, counters, leaf_at, leaf_cond):
            return
        for c in range(4):
            a0, a1, b0, b1 = asd.child_rect(c, i0, i1, j0, j1)
            if a0 > a1 or b0 > b1:
                continue
            rel = [asd.classify(E, TL, box, t, a0, a1, b0, b1, b0 + ob[0], b1 + ob[1],
                                a0 + ob[2], a1 + ob[3]) for t in pool_t]
            keep = [q for q, r in enumerate(rel) if r != asd.OUTSIDE]
            walk(a0, a1, b0, b1, pool_t[keep], np.array(rel, np.int8)[keep])

    walk(0, tris.height - 1, 0, tris.width - 1, root_t, root_r)
    return ids, counters, leaf_at, leaf_cond


def _plain_descent(tris, record):
    """ids, counters and record of one depth-first descent from the whole image."""
    (E, TL, inva, z, box, plane, zmin, zerr, _), (root_t, root_r) = _root_list(tris)
    ids, counters, leaf_at, leaf_cond = _outputs(tris, record)
    asd.subdivide_area(E, TL, inva, z, box, plane, zmin, zerr, tris.offsets, 0,
                       tris.height - 1, 0, tris.width - 1, root_t, root_r, True, ids,
                       counters, leaf_at, leaf_cond)
    return ids, counters, leaf_at, leaf_cond


def _compare(g, cam, samples, plain=True):
    rec = {}
    fb = area_subdivision(g, cam, None, samples, rec)
    tris = triangle_list(g, cam, None, samples)
    face = np.append(tris.face, -1)          # ids of -1 (background) pick the -1
    by = fb.stats["areas_by_stop_condition"]
    for ids, counters, leaf_at, leaf_cond in ([_plain_descent(tris, True)]
                                              + ([_plain_walk(tris)] if plain else [])):
        assert np.array_equal(fb.prim, face[ids])
        assert [fb.stats["areas_visited"]] + [by[k] for k in STOP_CONDITIONS] + \
            [fb.stats["areas_subdivided"]] == counters.tolist()
        assert np.array_equal(rec["leaf_at"], leaf_at)
        assert np.array_equal(rec["leaf_cond"], leaf_cond)
    return fb


@settings(max_examples=examples_in_suite(20), deadline=None)
@given(st.lists(st.tuples(*[st.floats(-3.0, 3.0)] * 9), min_size=1, max_size=30),
       st.sampled_from([1, 4]), st.sampled_from([(40, 32), (73, 19), (1, 9), (128, 96)]))
def test_parallel_top_levels_equal_one_descent(tris, samples, size):
    v = np.array(tris, float).reshape(-1, 3)
    v[:, 2] -= 2.0
    g = mesh(v, np.arange(len(v)).reshape(-1, 3))
    cam = look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), width=size[0], height=size[1], near=0.5)
    _compare(g, cam, samples)


@pytest.mark.parametrize("samples", [1, 4])
def test_stacked_squares_equal_one_descent(samples):
    # large surrounding squares at the top levels: condition 3 high in the tree, and
    # surrounding surfaces carried down
    w, h = 256, 192
    rng = np.random.default_rng(3)
    sq = []
    for k in range(40):
        x0, y0 = rng.uniform(-60, 250, 2)
        x1, y1 = x0 + rng.uniform(4, 200), y0 + rng.uniform(4, 200)
        sq.append(raster_square(x0, y0, x1, y1, -1.0 - 0.11 * k, w, h))
    fb = _compare(mesh(*stack(*sq)), pixel_ortho(w, h), samples)
    assert fb.stats["areas_by_stop_condition"]["surrounding_obscures"] > 0
