"""Warnock's area subdivision, compiled: the chapter's steps as numba kernels.

The steps, in the order a reader meets them below:

1. **The surfaces and the area** (:func:`prepare`): the raster core's triangle table
   (:func:`renderlab.raster.core.table_of`: canonical edge functions, top-left flags,
   ``1 / (2 |area|)``), and per triangle its sample bounding box (the rasterizer's,
   :func:`renderlab.raster.setup.sample_bbox`), its depth plane and rounding bound.
2. **The four relations** of a surface to an area (:func:`classify`): *outside* (no
   intersection: the sample boxes are apart, or one of the triangle's edges has every
   extreme sample of the area on its outer side), *surrounding* (every extreme sample of
   the area inside every edge, and the sample box holds the area), *inside* (the sample
   box lies within the area), else *overlapping*.
3. **The stopping tests** (``visit`` in :func:`subdivide_area`, the one place they are
   written): all surfaces
   outside (the background); only one inside, overlapping or surrounding surface (its own
   coverage); a surrounding surface obscures all the others (:func:`obscuring`: its
   plane's depth at the area's corners is nearer than every other surface's least depth
   over the area, with a rounding bound ``zerr`` so it fires only where it is strictly
   nearer at every sample); at a single pixel, each sample by depth (:func:`resolve_pixel`:
   the raster core's inside test, depth and tie rule).
4. **Subdivide into four** (:func:`child_rect`; two where a side is one pixel), each
   surface not outside the area classified against the children (:func:`split`), down to
   single pixels (:func:`subdivide_area`).

Exactness
---------
Coverage of a sample is the depth buffer's own test, evaluated with the same
floating-point expressions. The edge functions are monotone in each sample coordinate even
after rounding, so evaluating them at an area's extreme samples (its sample-box corners,
real sample positions) decides "no sample of the area is inside this edge" (outside) and
"every sample is inside all edges" (surrounding) exactly. The obscuring test compares plane
depths with a per-triangle rounding bound, so it only fires when the surrounding surface is
strictly nearer at every sample with the rasterizer's own arithmetic; the pixel resolve is
the rasterizer's depth expression bit for bit. The ids therefore equal the depth buffer's
on every sample.

Speed
-----
The first ``_PAR_LEVEL`` levels are visited breadth first (:func:`next_level`), the
candidates of each level classified against the children in parallel; the areas left at
that level cover disjoint pixels and are subdivided in parallel, each depth first
(:func:`subdivide_area`) with an explicit stack and one pool of candidate lists used as a
stack too. Shortcuts that leave every relation as defined in step 2 (the tests hold them
against plain forms): a surface surrounding an area surrounds its children, so it is
carried down unclassified; each edge is evaluated at two corners (the largest and smallest
of the monotone edge function) instead of four; the children of a 2 x 2 area with one
sample are classified by their samples; each candidate is classified against the four
children at once, the loads and edge products shared, only against the child its sample box
meets when it meets one; a child is visited as soon as its list is made, and only pushed
when it is to be subdivided; the obscuring test is only tried where a surface surrounds the
area. The quadtree, the explain record and the counters are the ones the plain definitions
give.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.core import (covers, depth_at, edge_inside, nearer, table_of,
                                   triangle_table)
from renderlab.raster.setup import sample_bbox
from renderlab.tolerances import TOL

__all__ = ["OUTSIDE", "OVERLAPPING", "INSIDE", "SURROUNDING", "RELATION_NAMES", "tables",
           "prepare", "subdivide", "warnock", "classify_triangle"]

#: The four relationships of a surface to an area (course section 5.1).
OUTSIDE, OVERLAPPING, INSIDE, SURROUNDING = 0, 1, 2, 3
RELATION_NAMES = ("outside", "overlapping", "inside", "surrounding")

#: Entries of the (6,) int64 counters: areas visited, stopped by each stopping test (all
#: outside, a single surface, a surrounding surface obscuring, a pixel), subdivided.
VISITED, ALL_OUTSIDE, SINGLE, OBSCURES, PIXEL, SUBDIVIDED = 0, 1, 2, 3, 4, 5

_ULP = 2.0 ** -52
#: Absolute slack added to the obscuring test's depth comparison (NDC units).
_ZSLACK = TOL.obscure_depth_slack


# ------------------------------------------------------------------ 1. the surfaces, the area
@njit(cache=True, parallel=True)
def _area_setup(xy, z, E, inva, offsets, width, height, box, plane, zmin, zerr, valid):
    """Per-triangle sample boxes, depth planes and rounding bounds.

    Parameters
    ----------
    xy, z : (m, 3, 2) float64, (m, 3) float64
        The raster corners and their NDC z.
    E, inva : (m, 3, 4) float64, (m,) float64
        The raster core's edge table (``A, B, ox, oy`` of edge k, opposite corner k) and
        ``1 / (2 |area|)``.
    offsets : (S, 2) float64
    width, height : int
    box : (m, 4) int64
        Out: the rasterizer's sample bounding box (i0, i1, j0, j1), inclusive.
    plane : (m, 5) float64
        Out: z0, dz/dx, dz/dy, x0, y0: ``z(x, y) = z0 + gx (x - x0) + gy (y - y0)``.
    zmin : (m,) float64
        Out: the nearest corner z.
    zerr : (m,) float64
        Out: bound on the rounding of the rasterizer's (and the plane's) z anywhere in the
        image.
    valid : (m,) bool
        In: the table's (non-zero area); out: also False with no sample in the image.
    """
    oxmin, oxmax, oymin, oymax = _offset_bounds(offsets)
    dimg = float(max(width, height)) + 2.0
    for t in prange(xy.shape[0]):
        if not valid[t]:
            continue
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
        xmn, xmx = min(x0, min(x1, x2)), max(x0, max(x1, x2))
        ymn, ymx = min(y0, min(y1, y2)), max(y0, max(y1, y2))
        i0, i1, j0, j1 = sample_bbox(xmn, xmx, ymn, ymx, oxmin, oxmax, oymin, oymax,
                                     width, height)
        box[t, 0], box[t, 1], box[t, 2], box[t, 3] = i0, i1, j0, j1
        if i0 > i1 or j0 > j1:
            valid[t] = False
            continue
        a0, b0, a1, b1, a2, b2 = E[t, 0, 0], E[t, 0, 1], E[t, 1, 0], E[t, 1, 1], E[t, 2, 0], \
            E[t, 2, 1]
        ia = inva[t]
        gx = -(b0 * z0 + b1 * z1 + b2 * z2) * ia
        gy = (a0 * z0 + a1 * z1 + a2 * z2) * ia
        plane[t, 0], plane[t, 1], plane[t, 2], plane[t, 3], plane[t, 4] = z0, gx, gy, x0, y0
        zmin[t] = min(z0, min(z1, z2))
        zabs = max(abs(z0), max(abs(z1), abs(z2)))
        d = dimg + max(xmx - xmn, ymx - ymn)
        coef = (abs(a0) + abs(b0) + abs(a1) + abs(b1) + abs(a2) + abs(b2)) * d * ia
        zerr[t] = 64.0 * _ULP * (coef + 3.0) * (zabs + (abs(gx) + abs(gy)) * d + 1.0)


def _tables(xy, z, E, TL, inva, valid, offsets, width, height):
    """The area tables beside the raster core's ones: (E, TL, inva, z, box, plane, zmin,
    zerr, valid)."""
    m = len(xy)
    box = np.zeros((m, 4), np.int64)
    plane, zmin, zerr = np.zeros((m, 5)), np.zeros(m), np.zeros(m)
    if m:
        _area_setup(xy, z, E, inva, offsets, width, height, box, plane, zmin, zerr, valid)
    return E, TL, inva, z, box, plane, zmin, zerr, valid


def tables(xy, z, offsets, width: int, height: int):
    """Step 1 for raster corners ``xy`` (m, 3, 2) and NDC z (m, 3): the tuple of
    :func:`prepare`."""
    xy = np.ascontiguousarray(xy, np.float64)
    m = len(xy)
    E, TL = np.empty((m, 3, 4)), np.empty((m, 3), np.bool_)
    inva, valid = np.empty(m), np.empty(m, np.bool_)
    if m:
        triangle_table(xy, E, TL, inva, valid)
    return _tables(xy, np.ascontiguousarray(z, np.float64), E, TL, inva, valid, offsets,
                   width, height)


def prepare(tris):
    """Step 1 for a :class:`~renderlab.raster.triangles.TriangleList`.

    Returns
    -------
    tuple
        ``E, TL, inva, z, box, plane, zmin, zerr, valid``: the raster core's table
        (:func:`renderlab.raster.core.table_of`) and :func:`_area_setup`'s arrays; ``valid``
        False for triangles that cover no sample of the image.
    """
    E, TL, inva, valid, z = table_of(tris)
    return _tables(np.ascontiguousarray(tris.xy), z, E, TL, inva, valid, tris.offsets,
                   tris.width, tris.height)


@njit(cache=True)
def _offset_bounds(offsets):
    """(oxmin, oxmax, oymin, oymax) of the sample offsets (S, 2): an area's extreme
    sample coordinates are its pixel bounds plus these."""
    return (offsets[:, 0].min(), offsets[:, 0].max(), offsets[:, 1].min(),
            offsets[:, 1].max())


# ------------------------------------------------------------------ 2. the four relations
@njit(cache=True)
def _edge_in(E, TL, t, k, px, py):
    """Whether the point ``(px, py)`` is on the inner side of triangle t's edge k."""
    return edge_inside(E[t, k, 0] * (py - E[t, k, 3]) - E[t, k, 1] * (px - E[t, k, 2]),
                       TL[t, k])


@njit(cache=True)
def _relation(hit, allin, hold, within):
    """The relation from the tests of :func:`classify`: not separated (``hit``), every
    extreme sample inside every edge (``allin``), the sample box holds the area (``hold``)
    or lies within it (``within``). Branch-free: OUTSIDE 0, OVERLAPPING 1, INSIDE 2,
    SURROUNDING 3."""
    s = allin & hold
    return np.int8(hit) * (np.int8(1) + np.int8(within | s) + np.int8(s))


@njit(cache=True)
def classify(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1):
    """Relation of triangle t to the area of pixels [i0, i1] x [j0, j1].

    ``cx0, cx1, cy0, cy1`` are the area's extreme sample coordinates (its sample box).
    Returns OUTSIDE, OVERLAPPING, INSIDE or SURROUNDING.
    """
    bi0, bi1, bj0, bj1 = box[t, 0], box[t, 1], box[t, 2], box[t, 3]
    # separating axes x and y: the rasterizer never looks outside the sample box
    if bj1 < j0 or bj0 > j1 or bi1 < i0 or bi0 > i1:
        return OUTSIDE
    # Edge k, ``A (py - oy) - B (px - ox)``, is monotone in each sample coordinate (also
    # rounded), so over the rectangle it is largest at the corner (B > 0 ? cx0 : cx1,
    # A > 0 ? cy1 : cy0) and smallest at the opposite one: no corner inside the edge iff
    # that largest corner is not, all four iff the smallest one is.
    allin = True
    for k in range(3):
        a, b = E[t, k, 0], E[t, k, 1]
        hx, lx = (cx0, cx1) if b > 0.0 else (cx1, cx0)
        hy, ly = (cy1, cy0) if a > 0.0 else (cy0, cy1)
        if not _edge_in(E, TL, t, k, hx, hy):
            return OUTSIDE          # separating axis: this edge's normal
        if allin and not _edge_in(E, TL, t, k, lx, ly):
            allin = False
    return _relation(True, allin, bi0 <= i0 and bi1 >= i1 and bj0 <= j0 and bj1 >= j1,
                     bi0 >= i0 and bi1 <= i1 and bj0 >= j0 and bj1 <= j1)


@njit(cache=True, parallel=True)
def relations(E, TL, box, valid, offsets, i0, i1, j0, j1, out):
    """Relation of every triangle to one area: out (m,) int8 (OUTSIDE where not valid)."""
    oxmin, oxmax, oymin, oymax = _offset_bounds(offsets)
    cx0, cx1, cy0, cy1 = j0 + oxmin, j1 + oxmax, i0 + oymin, i1 + oymax
    for t in prange(E.shape[0]):
        out[t] = classify(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1) \
            if valid[t] else OUTSIDE


@njit(cache=True)
def candidates(rel):
    """The triangles not outside (ascending: submission order) and their relations, from
    :func:`relations`' ``rel``: ((n,) int32, (n,) int8)."""
    keep = np.flatnonzero(rel != OUTSIDE)
    return keep.astype(np.int32), rel[keep]


@njit(cache=True)
def _edge_in_children(a, b, ox, oy, tl, xs, ys):
    """One edge ``a (py - oy) - b (px - ox)`` at the extreme sample corners of an area's
    four children, the products shared between children (each value is the expression of
    :func:`_edge_in`, bit for bit).

    ``xs``: the children's extreme sample x, (left min, left max, right min, right max);
    ``ys`` likewise in y (top, bottom). Returns, for children 0..3 (row-major), whether
    the largest corner of the edge function is inside the edge and whether the smallest
    is: (h0, l0, h1, l1, h2, l2, h3, l3).
    """
    bx0 = b * (xs[0] - ox)
    bx1 = b * (xs[1] - ox)
    bx2 = b * (xs[2] - ox)
    bx3 = b * (xs[3] - ox)
    ay0 = a * (ys[0] - oy)
    ay1 = a * (ys[1] - oy)
    ay2 = a * (ys[2] - oy)
    ay3 = a * (ys[3] - oy)
    # largest at the smallest x when b > 0, at the largest y when a > 0 (as classify)
    if b > 0.0:
        hl, ll, hr, lr = bx0, bx1, bx2, bx3
    else:
        hl, ll, hr, lr = bx1, bx0, bx3, bx2
    if a > 0.0:
        ht, lt, hb, lb = ay1, ay0, ay3, ay2
    else:
        ht, lt, hb, lb = ay0, ay1, ay2, ay3
    return (edge_inside(ht - hl, tl), edge_inside(lt - ll, tl), edge_inside(ht - hr, tl),
            edge_inside(lt - lr, tl), edge_inside(hb - hl, tl), edge_inside(lb - ll, tl),
            edge_inside(hb - hr, tl), edge_inside(lb - lr, tl))


@njit(cache=True)
def _children_relations(E, TL, box, t, i0, i1, j0, j1, im, jm, xs, ys):
    """Relations of triangle t to the four children of area [i0, i1] x [j0, j1] split at
    row ``im`` and column ``jm`` (children 0..3 row-major; a child that does not exist
    gets a meaningless value): :func:`classify` of each child, with the loads and the
    edge products shared. t must not be outside the parent (its sample box meets it).
    ``xs``, ``ys``: as :func:`_edge_in_children`.

    When the sample box meets one child only (small triangles in large areas), the edges
    are evaluated at that child's two corners per edge alone; otherwise at all four
    children's, with no early exit (a branch per test costs more than the arithmetic it
    saves).
    """
    bi0, bi1, bj0, bj1 = box[t, 0], box[t, 1], box[t, 2], box[t, 3]
    # separating axes x and y (the box meets the parent, so one comparison per side)
    top, bot = bi0 <= im, bi1 > im
    lef, rig = bj0 <= jm, bj1 > jm
    h0, h1, h2, h3 = top & lef, top & rig, bot & lef, bot & rig
    if not ((top & bot) | (lef & rig)):
        # the box meets one child only: its edges evaluated at that child's corners alone
        cx0, cx1 = (xs[0], xs[1]) if lef else (xs[2], xs[3])
        cy0, cy1 = (ys[0], ys[1]) if top else (ys[2], ys[3])
        hit = True
        allin = True
        for k in range(3):
            a, b, ox, oy, tl = E[t, k, 0], E[t, k, 1], E[t, k, 2], E[t, k, 3], TL[t, k]
            hx, lx = (cx0, cx1) if b > 0.0 else (cx1, cx0)
            hy, ly = (cy1, cy0) if a > 0.0 else (cy0, cy1)
            hit &= edge_inside(a * (hy - oy) - b * (hx - ox), tl)
            allin &= edge_inside(a * (ly - oy) - b * (lx - ox), tl)
        a0, a1 = (i0, im) if top else (im + 1, i1)
        b0, b1 = (j0, jm) if lef else (jm + 1, j1)
        r = _relation(hit, allin, bi0 <= a0 and bi1 >= a1 and bj0 <= b0 and bj1 >= b1,
                      bi0 >= a0 and bi1 <= a1 and bj0 >= b0 and bj1 <= b1)
        o = np.int8(OUTSIDE)
        return (r if h0 else o, r if h1 else o, r if h2 else o, r if h3 else o)
    l0 = l1 = l2 = l3 = True
    # edge normals: every edge evaluated for every child
    for k in range(3):
        g0, m0, g1, m1, g2, m2, g3, m3 = _edge_in_children(
            E[t, k, 0], E[t, k, 1], E[t, k, 2], E[t, k, 3], TL[t, k], xs, ys)
        h0 &= g0
        h1 &= g1
        h2 &= g2
        h3 &= g3
        l0 &= m0
        l1 &= m1
        l2 &= m2
        l3 &= m3
    hold_t, hold_b = bi0 <= i0 and bi1 >= im, bi0 <= im + 1 and bi1 >= i1
    hold_l, hold_r = bj0 <= j0 and bj1 >= jm, bj0 <= jm + 1 and bj1 >= j1
    in_t, in_b = bi0 >= i0 and bi1 <= im, bi0 >= im + 1 and bi1 <= i1
    in_l, in_r = bj0 >= j0 and bj1 <= jm, bj0 >= jm + 1 and bj1 <= j1
    return (_relation(h0, l0, hold_t and hold_l, in_t and in_l),
            _relation(h1, l1, hold_t and hold_r, in_t and in_r),
            _relation(h2, l2, hold_b and hold_l, in_b and in_l),
            _relation(h3, l3, hold_b and hold_r, in_b and in_r))


@njit(cache=True)
def _pixels_in(E, TL, box, t, im, jm, xs, ys):
    """:func:`_children_relations` where every child is one pixel with one sample (an area
    of at most 2 x 2 pixels, S = 1): SURROUNDING where the sample is inside, else OUTSIDE,
    two products per edge and pixel row / column."""
    bi0, bi1, bj0, bj1 = box[t, 0], box[t, 1], box[t, 2], box[t, 3]
    top, bot = bi0 <= im, bi1 > im
    lef, rig = bj0 <= jm, bj1 > jm
    h0, h1, h2, h3 = top & lef, top & rig, bot & lef, bot & rig
    for k in range(3):
        a, b, ox, oy, tl = E[t, k, 0], E[t, k, 1], E[t, k, 2], E[t, k, 3], TL[t, k]
        bl = b * (xs[0] - ox)
        br = b * (xs[2] - ox)
        at = a * (ys[0] - oy)
        ab = a * (ys[2] - oy)
        h0 &= edge_inside(at - bl, tl)
        h1 &= edge_inside(at - br, tl)
        h2 &= edge_inside(ab - bl, tl)
        h3 &= edge_inside(ab - br, tl)
    s = np.int8(SURROUNDING)
    return np.int8(h0) * s, np.int8(h1) * s, np.int8(h2) * s, np.int8(h3) * s


@njit(cache=True)
def split(E, TL, box, t, r, i0, i1, j0, j1, im, jm, xs, ys, pix):
    """Relations of triangle t (relation ``r`` to the parent, not outside) to the four
    children of the parent split at row ``im`` and column ``jm``: (r0, r1, r2, r3) int8.

    A surface surrounding the parent surrounds every child (the edge functions are
    monotone in the sample coordinates, so the children's extreme samples, within the
    parent's, are inside every edge too, and the sample box holds the parent). ``pix``:
    the children are one-sample pixels (:func:`_pixels_in`). ``xs``, ``ys``: the
    children's extreme sample coordinates (:func:`_edge_in_children`).
    """
    if r == SURROUNDING:
        s = np.int8(SURROUNDING)
        return s, s, s, s
    if pix:
        return _pixels_in(E, TL, box, t, im, jm, xs, ys)
    return _children_relations(E, TL, box, t, i0, i1, j0, j1, im, jm, xs, ys)


# ------------------------------------------------------------------ 3. the stopping tests
@njit(cache=True)
def _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, cond):
    """Recording: the leaf's top-left pixel (``i0 * W + j0``) and its stopping test on
    every pixel of the leaf; nothing when the record arrays are empty (a plain render)."""
    if leaf_at.shape[0] == 0:
        return
    w = leaf_at.shape[1]
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            leaf_at[i, j] = i0 * w + j0
            leaf_cond[i, j] = cond


@njit(cache=True)
def _plane_range(plane, t, cx0, cx1, cy0, cy1):
    """(min, max) of triangle t's depth plane over the rectangle's four corners."""
    z0, gx, gy, x0, y0 = plane[t, 0], plane[t, 1], plane[t, 2], plane[t, 3], plane[t, 4]
    a = z0 + gx * (cx0 - x0) + gy * (cy0 - y0)
    b = z0 + gx * (cx1 - x0) + gy * (cy0 - y0)
    c = z0 + gx * (cx0 - x0) + gy * (cy1 - y0)
    d = z0 + gx * (cx1 - x0) + gy * (cy1 - y0)
    return min(min(a, b), min(c, d)), max(max(a, b), max(c, d))


@njit(cache=True)
def obscuring(pool_t, pool_r, start, top, plane, zmin, zerr, cx0, cx1, cy0, cy1):
    """The surrounding surface of the area's list ``pool_t[start:top]`` that obscures all
    the others over the area, whose sample box corners are ``cx0..cx1`` x ``cy0..cy1``, or
    -1 for none.

    The surrounding surface with the nearest greatest depth over the area (its plane at the
    four corners, plus its rounding bound) obscures the others when that depth is nearer
    than each other's least depth over the area (its nearest corner, or its own plane's
    least over the area's corners if larger, minus its rounding bound).
    """
    best = -1
    bestz = np.inf
    for q in range(start, top):
        if pool_r[q] == SURROUNDING:
            t = pool_t[q]
            zmx = _plane_range(plane, t, cx0, cx1, cy0, cy1)[1] + zerr[t]
            if zmx < bestz:
                bestz = zmx
                best = t
    if best < 0:
        return -1
    for q in range(start, top):
        t = pool_t[q]
        if t == best:
            continue
        lo = max(zmin[t], _plane_range(plane, t, cx0, cx1, cy0, cy1)[0])
        if not (bestz + _ZSLACK < lo - zerr[t]):
            return -1
    return best


@njit(cache=True)
def resolve_pixel(E, TL, inva, z, offsets, pool_t, start, top, i0, j0, ids):
    """Each sample of pixel (i0, j0) by depth among ``pool_t[start:top]`` with the raster
    core's inside test, depth and tie rule (the depth buffer's), into ``ids[i0, j0]``."""
    for k in range(offsets.shape[0]):
        px = j0 + offsets[k, 0]
        py = i0 + offsets[k, 1]
        bz = np.inf
        bt = -1
        for q in range(start, top):
            t = pool_t[q]
            inside, e0, e1, e2 = covers(E, TL, t, px, py)
            zz = depth_at(z, inva, t, e0, e1, e2)
            if inside and nearer(zz, t, bz, bt):
                bz, bt = zz, t
        ids[i0, j0, k] = bt


# ------------------------------------------------------------------ 4. subdivide into four
@njit(cache=True)
def child_rect(c, i0, i1, j0, j1):
    """Rows and columns of child c (0..3, row-major) of an area: a0, a1, b0, b1 (empty
    when a0 > a1 or b0 > b1: a side of one pixel is split in two only along the other)."""
    im = (i0 + i1) // 2
    jm = (j0 + j1) // 2
    a0 = i0 if c < 2 else im + 1
    a1 = im if c < 2 else i1
    b0 = j0 if c % 2 == 0 else jm + 1
    b1 = jm if c % 2 == 0 else j1
    return a0, a1, b0, b1


@njit(cache=True)
def _children_bounds(i0, i1, j0, j1, ob, S):
    """The split of an area: (im, jm, xs, ys, pix) for :func:`split`."""
    im = (i0 + i1) // 2
    jm = (j0 + j1) // 2
    xs = (j0 + ob[0], jm + ob[1], jm + 1 + ob[0], j1 + ob[1])
    ys = (i0 + ob[2], im + ob[3], im + 1 + ob[2], i1 + ob[3])
    return im, jm, xs, ys, S == 1 and i1 - i0 <= 1 and j1 - j0 <= 1


@njit(cache=True)
def subdivide_area(E, TL, inva, z, box, plane, zmin, zerr, offsets, i0r, i1r, j0r, j1r,
                   cand_t, cand_r, subdivide, ids, counts, leaf_at, leaf_cond):
    """The stopping tests of one area and, unless they finish it, Warnock's subdivision
    of it, depth first with an explicit stack.

    Parameters
    ----------
    E, TL, inva, z, box, plane, zmin, zerr
        From :func:`prepare`.
    offsets : (S, 2) float64
    i0r, i1r, j0r, j1r : int
        The area (pixel rows and columns, inclusive).
    cand_t : (n,) int32
        Triangles not outside the area, ascending (submission order).
    cand_r : (n,) int8
        Their relation to the area.
    subdivide : bool
        False: only the area's own stopping tests (the breadth-first levels subdivide it
        themselves).
    ids : (H, W, S) int32
        Out (pre-filled with -1): visible triangle per sample.
    counts : (6,) int64
        Out, accumulated: see :data:`VISITED` (counted locally and added at the end:
        threads write to neighbouring rows).
    leaf_at, leaf_cond : (H, W) int32, (H, W) int8, or both (0, 0)
        Recording (``renderlab explain``): out, per pixel, the top-left pixel index
        ``i0 * W + j0`` of the leaf area holding it and the index in ``STOP_CONDITIONS`` of
        the test that ended it. Empty: nothing recorded.

    Returns
    -------
    bool
        Whether the stopping tests finished the area itself.

    Notes
    -----
    The stopping tests are ``visit``, written here once as an inner function: numba
    inlines it with the arrays it reads in place, where a call (or an inlined function)
    taking them as arguments would count a reference to each on every visit, more than
    the visit itself costs. A subdivided area's candidates are classified against its four
    children in one pass (:func:`split`), each child's list going to its own slot of n
    entries above the parent's list (slot 3 - c for child c; the slots of a path take at
    most 4 n0 per level). Each child is visited as soon as its list is made and pushed
    only when it is to be subdivided; children are pushed last-first, so the area on top
    of the stack owns the topmost list and popping it frees everything above. Every area
    writes its own samples only, so ids, counters and the record do not depend on the
    order of visits.
    """
    S = offsets.shape[0]
    ob = _offset_bounds(offsets)
    counters = np.zeros(6, np.int64)
    n0 = cand_t.shape[0]
    record = leaf_at.shape[0] > 0
    # Sizes fixed up front (no reallocation in the loop: that costs reference counting on
    # every pass). Each subdivision halves the longer side, so an area is at most
    # ``levels`` subdivisions above a pixel; the pool holds the root list plus, per level
    # of the current path, the children's lists (at most 4 times the parent's, itself at
    # most n0), and the stack at most 4 entries per level. np.empty reserves the pool
    # without touching it: memory follows the lists actually made.
    levels = 1
    while (1 << (levels - 1)) < max(i1r - i0r + 1, j1r - j0r + 1):
        levels += 1
    size = n0 * (4 * levels + 1) + 4 if subdivide else n0
    pool_t = np.empty(size, np.int32)
    pool_r = np.empty(size, np.int8)
    pool_t[:n0] = cand_t
    pool_r[:n0] = cand_r

    def visit(i0, i1, j0, j1, start, n, surrounded):
        """The stopping tests of area [i0, i1] x [j0, j1], whose surfaces not outside it
        are ``pool_t[start:start + n]``: fill its samples when one holds, count the visit
        and its outcome, record the leaf (at its ``STOP_CONDITIONS`` index, its counter's
        - 1). ``surrounded``: whether any of the list may surround the area (False: the
        obscuring test cannot hold). True when the area is finished."""
        top = start + n
        counters[VISITED] += 1
        stop = SUBDIVIDED
        if n == 0:                    # all surfaces outside: the background
            stop = ALL_OUTSIDE
        elif n == 1:                  # only one surface in the area: its own coverage
            stop = SINGLE
            t = pool_t[start]
            if pool_r[start] == SURROUNDING:      # every sample of the area
                for i in range(i0, i1 + 1):
                    for j in range(j0, j1 + 1):
                        for k in range(S):
                            ids[i, j, k] = t
            else:                                 # the samples inside, in its box
                for i in range(max(i0, box[t, 0]), min(i1, box[t, 1]) + 1):
                    for j in range(max(j0, box[t, 2]), min(j1, box[t, 3]) + 1):
                        for k in range(S):
                            if covers(E, TL, t, j + offsets[k, 0], i + offsets[k, 1])[0]:
                                ids[i, j, k] = t
        else:                         # a surrounding surface obscures all the others
            best = obscuring(pool_t, pool_r, start, top, plane, zmin, zerr, j0 + ob[0],
                             j1 + ob[1], i0 + ob[2], i1 + ob[3]) if surrounded else -1
            if best >= 0:
                stop = OBSCURES
                for i in range(i0, i1 + 1):
                    for j in range(j0, j1 + 1):
                        for k in range(S):
                            ids[i, j, k] = best
            elif i0 == i1 and j0 == j1:   # a single pixel: each sample by depth
                stop = PIXEL
                resolve_pixel(E, TL, inva, z, offsets, pool_t, start, top, i0, j0, ids)
        counters[stop] += 1
        if stop != SUBDIVIDED and record:
            _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, stop - 1)
        return stop != SUBDIVIDED

    def keep(slot, n, u, t, r):
        """Append t with relation r to the list at ``slot`` of length n (u of them
        surrounding): written unconditionally, kept when not outside (no branch to
        mispredict). Returns the new (n, u)."""
        pool_t[slot + n] = t
        pool_r[slot + n] = r
        return n + (r != OUTSIDE), u + (r == SURROUNDING)

    finished = visit(i0r, i1r, j0r, j1r, 0, n0, True)
    stack = np.empty((4 * levels + 4, 6), np.int64)    # i0, i1, j0, j1, list start, length
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = i0r, i1r, j0r, j1r
    stack[0, 4], stack[0, 5] = 0, n0
    sp = 0 if finished or not subdivide else 1
    while sp > 0:
        sp -= 1
        i0, i1, j0, j1 = stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3]
        start, n = stack[sp, 4], stack[sp, 5]
        top = start + n
        im, jm, xs, ys, pix = _children_bounds(i0, i1, j0, j1, ob, S)
        s3 = top
        s2 = s3 + n
        s1 = s2 + n
        s0 = s1 + n
        n0c = n1c = n2c = n3c = 0
        u0 = u1 = u2 = u3 = 0
        for q in range(start, top):
            t = pool_t[q]
            r0, r1, r2, r3 = split(E, TL, box, t, pool_r[q], i0, i1, j0, j1, im, jm, xs, ys,
                                   pix)
            n0c, u0 = keep(s0, n0c, u0, t, r0)
            n1c, u1 = keep(s1, n1c, u1, t, r1)
            n2c, u2 = keep(s2, n2c, u2, t, r2)
            n3c, u3 = keep(s3, n3c, u3, t, r3)
        slots, sizes, surr = (s0, s1, s2, s3), (n0c, n1c, n2c, n3c), (u0, u1, u2, u3)
        for c in range(3, -1, -1):
            a0, a1, b0, b1 = child_rect(c, i0, i1, j0, j1)
            if a0 > a1 or b0 > b1:
                continue
            if not visit(a0, a1, b0, b1, slots[c], sizes[c], surr[c] > 0):
                stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = a0, a1, b0, b1
                stack[sp, 4], stack[sp, 5] = slots[c], sizes[c]
                sp += 1
    for c in range(6):
        counts[c] += counters[c]
    return finished


#: The first levels of the subdivision are run level by level, each area's candidates
#: classified in parallel; the areas still to do at this level (at most 4**_PAR_LEVEL) are
#: then processed in parallel, each depth first.
_PAR_LEVEL = 3


@njit(cache=True, parallel=True)
def next_level(E, TL, inva, z, box, plane, zmin, zerr, offsets, areas, pool_t, pool_r, ids,
               counters, leaf_at, leaf_cond):
    """One breadth-first level: visit every area of ``areas`` and classify the candidates
    of those to subdivide against their children, all parents' candidates in one parallel
    loop.

    Parameters
    ----------
    areas : (na, 6) int64
        i0, i1, j0, j1, list start, list length of each area (lists in ``pool_t``,
        ``pool_r``).
    pool_t, pool_r : (n,) int32, (n,) int8
        The areas' candidate lists and relations.

    Returns
    -------
    areas, pool_t, pool_r
        The children to visit next, with their lists, in area order then child order.
    """
    S = offsets.shape[0]
    ob = _offset_bounds(offsets)
    na = areas.shape[0]
    go = np.zeros(na, np.bool_)
    total = 0
    nareas = 0
    for a in range(na):
        s, n = areas[a, 4], areas[a, 5]
        go[a] = not subdivide_area(E, TL, inva, z, box, plane, zmin, zerr, offsets,
                                   areas[a, 0], areas[a, 1], areas[a, 2], areas[a, 3],
                                   pool_t[s:s + n], pool_r[s:s + n], False, ids, counters,
                                   leaf_at, leaf_cond)
        if go[a]:
            total += areas[a, 5]
            for c in range(4):
                a0, a1, b0, b1 = child_rect(c, areas[a, 0], areas[a, 1], areas[a, 2],
                                            areas[a, 3])
                nareas += a0 <= a1 and b0 <= b1
    src = np.empty(total, np.int64)          # pool index of each entry
    own = np.empty(total, np.int64)          # its parent area
    base = 0
    for a in range(na):
        if go[a]:
            for q in range(areas[a, 5]):
                src[base + q] = areas[a, 4] + q
                own[base + q] = a
            base += areas[a, 5]
    crel = np.empty((total, 4), np.int8)     # relation to each child, OUTSIDE for none
    for q in prange(total):
        a = own[q]
        i0, i1, j0, j1 = areas[a, 0], areas[a, 1], areas[a, 2], areas[a, 3]
        im, jm, xs, ys, pix = _children_bounds(i0, i1, j0, j1, ob, S)
        c0, c1, c2, c3 = split(E, TL, box, pool_t[src[q]], pool_r[src[q]], i0, i1, j0, j1,
                               im, jm, xs, ys, pix)
        o = np.int8(OUTSIDE)
        # a side of one pixel is split in two only along the other
        crel[q, 0] = c0
        crel[q, 1] = c1 if j1 > j0 else o
        crel[q, 2] = c2 if i1 > i0 else o
        crel[q, 3] = c3 if i1 > i0 and j1 > j0 else o
    ntot = 0
    for q in range(total):
        for c in range(4):
            ntot += crel[q, c] != OUTSIDE
    nxt_t = np.empty(ntot, np.int32)
    nxt_r = np.empty(ntot, np.int8)
    nxt = np.empty((nareas, 6), np.int64)
    k = 0
    top = 0
    base = 0
    for a in range(na):
        if not go[a]:
            continue
        start, n = areas[a, 4], areas[a, 5]
        for c in range(4):
            a0, a1, b0, b1 = child_rect(c, areas[a, 0], areas[a, 1], areas[a, 2],
                                        areas[a, 3])
            if a0 > a1 or b0 > b1:
                continue
            nxt[k, 0], nxt[k, 1], nxt[k, 2], nxt[k, 3], nxt[k, 4] = a0, a1, b0, b1, top
            for q in range(n):
                r = crel[base + q, c]
                if r != OUTSIDE:
                    nxt_t[top] = pool_t[start + q]
                    nxt_r[top] = r
                    top += 1
            nxt[k, 5] = top - nxt[k, 4]
            k += 1
        base += n
    return nxt, nxt_t, nxt_r


@njit(cache=True, parallel=True)
def warnock(E, TL, inva, z, box, plane, zmin, zerr, valid, offsets, width, height, ids,
            counters, leaf_at, leaf_cond):
    """Warnock's subdivision of the whole viewport.

    The whole viewport's list (:func:`relations`), then ``_PAR_LEVEL`` levels breadth
    first (:func:`next_level`); the areas left are independent (disjoint pixels), each
    subdivided depth first (:func:`subdivide_area`) in parallel from the list the top
    levels passed down to it.

    Parameters
    ----------
    E, TL, inva, z, box, plane, zmin, zerr, valid
        From :func:`prepare`.
    offsets : (S, 2) float64
    width, height : int
    ids : (H, W, S) int32
        Out (pre-filled with -1).
    counters : (6,) int64
        Out: see :data:`VISITED`.
    leaf_at, leaf_cond : (H, W) int32, (H, W) int8, or (0, 0)
        Out when non-empty: see :func:`subdivide_area`.
    """
    rel = np.empty(E.shape[0], np.int8)
    relations(E, TL, box, valid, offsets, 0, height - 1, 0, width - 1, rel)
    pool_t, pool_r = candidates(rel)
    areas = np.empty((1, 6), np.int64)
    areas[0, 0], areas[0, 1], areas[0, 2], areas[0, 3] = 0, height - 1, 0, width - 1
    areas[0, 4], areas[0, 5] = 0, pool_t.shape[0]
    for _level in range(_PAR_LEVEL):
        areas, pool_t, pool_r = next_level(E, TL, inva, z, box, plane, zmin, zerr, offsets,
                                           areas, pool_t, pool_r, ids, counters, leaf_at,
                                           leaf_cond)
    ntask = areas.shape[0]
    # even-numbered areas first, then odd ones: prange hands each thread a contiguous
    # block, which then spans the whole image rather than one part of it
    order = np.concatenate((np.arange(0, ntask, 2), np.arange(1, ntask, 2)))
    part = np.zeros((max(ntask, 1), 6), np.int64)
    for kk in prange(ntask):
        k = order[kk]
        s, n = areas[k, 4], areas[k, 5]
        subdivide_area(E, TL, inva, z, box, plane, zmin, zerr, offsets, areas[k, 0],
                       areas[k, 1], areas[k, 2], areas[k, 3], pool_t[s:s + n],
                       pool_r[s:s + n], True, ids, part[k], leaf_at, leaf_cond)
    for k in range(ntask):
        for c in range(6):
            counters[c] += part[k, c]


def subdivide(tris, record: bool = False):
    """Warnock's subdivision of a triangle list, compiled: ``(ids, counters, leaf_at,
    leaf_cond)`` as :func:`renderlab.visibility.area_subdivision.reference.subdivide`
    returns them (the counters indexed by :data:`VISITED` ...)."""
    h, w, s = tris.height, tris.width, len(tris.offsets)
    ids = np.full((h, w, s), -1, np.int32)
    counters = np.zeros(6, np.int64)
    shape = (h, w) if record else (0, 0)
    leaf_at = np.full(shape, -1, np.int32)
    leaf_cond = np.full(shape, -1, np.int8)
    if h * w:
        warnock(*prepare(tris), tris.offsets, w, h, ids, counters, leaf_at, leaf_cond)
    return ids, counters, leaf_at, leaf_cond


def classify_triangle(xy, area, offsets=None, width: int = 1 << 20,
                      height: int = 1 << 20) -> str:
    """The relation of one raster triangle to one area (for tests and teaching).

    Parameters
    ----------
    xy : (3, 2) array_like
        Raster corners (x right, y down).
    area : tuple of int
        ``(i0, i1, j0, j1)``: rows i0..i1 and columns j0..j1, inclusive.
    offsets : (S, 2) array_like, optional
        Sample offsets; default the pixel centre.
    width, height : int
        Image size (the triangle's sample box is clamped to it).

    Returns
    -------
    str
        One of ``RELATION_NAMES``: 'outside', 'overlapping', 'inside', 'surrounding'.
    """
    xy = np.ascontiguousarray(np.asarray(xy, np.float64).reshape(1, 3, 2))
    off = np.ascontiguousarray(np.asarray([[0.5, 0.5]] if offsets is None else offsets,
                                          np.float64).reshape(-1, 2))
    E, TL, _, _, box, _, _, _, valid = tables(xy, np.zeros((1, 3)), off, width, height)
    out = np.zeros(1, np.int8)
    i0, i1, j0, j1 = (int(v) for v in area)
    relations(E, TL, box, valid, off, i0, i1, j0, j1, out)
    return RELATION_NAMES[int(out[0])]


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
