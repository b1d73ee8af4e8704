"""The area-subdivision method (Warnock's algorithm; course section 5, "Area-Subdivision
Method"), an image-space method.

The viewing area is divided into four (nearly) equal parts, recursively, until each area is
easy to decide. Every area carries the list of surfaces (screen-space triangles of
:func:`~renderlab.raster.triangles.triangle_list`) that are *not outside* it; each of those
is classified by one of the course's four relationships:

* **surrounding**: the triangle encloses the area (every sample of the area is inside it);
* **overlapping**: partly inside, partly outside;
* **inside**: the triangle lies entirely within the area (its sample bounding box does);
* **outside**: no intersection, by a separating-axis test between the triangle and the
  area's rectangle (the two box axes, then the three edge normals).

No further subdivision is needed when

1. all surfaces are outside: the area shows the background;
2. only one inside, overlapping or surrounding surface is in the area: the area is filled
   from it alone (its per-sample coverage, no depth);
3. a surrounding surface obscures all the others: its depth (the plane of the triangle:
   NDC z is affine in screen space) at the area's four corners is nearer than every other
   surface's minimum depth over the area (bounded below by its nearest vertex and by its
   own plane at the area's corners, whichever is larger): the area is filled from it.

Otherwise the area is split into four (unevenly when a side is odd, into two when a side is
one pixel), down to single pixels, where each sample is resolved by depth among the area's
candidates: nearest wins, the first submitted on exact ties (as the depth buffer).

Exactness
---------
Coverage of a sample by a triangle is the depth buffer's own test (canonical edges from
:func:`renderlab.raster.rasterize.edge_setup`, the top-left rule, the rasterizer's
sample-bounding-box from :func:`renderlab.raster.setup.sample_bbox`), evaluated with the
same floating-point expressions. The edge functions are monotone in each sample coordinate
even after rounding, so evaluating them at the area's extreme samples (its sample-bbox
corners, which are real sample positions) decides "no sample of the area is inside this
edge" (outside) and "every sample is inside all edges" (surrounding) exactly. Condition 3
compares plane depths with a per-triangle rounding bound (``zerr``), so it only fires when
the surrounding surface is strictly nearer at every sample with the rasterizer's own
arithmetic; the pixel-level resolve uses the rasterizer's depth expression bit for bit. The
result's ``prim`` therefore equals the depth buffer's on every sample.

The first ``_PAR_LEVEL`` levels are visited breadth first, the candidates of each level
classified against the children in parallel; the areas left at that level cover disjoint
pixels and are subdivided in parallel (``prange``), each depth first with an explicit stack
and one pool of candidate lists used as a stack too: children's lists go above the parent's
in the order the children are pushed, so the area on top of the stack always owns the
topmost list and popping it frees everything above. Shortcuts that leave every relation as
defined above (tested against the plain forms in
``tests/visibility/test_18_area_subdivision_paths.py``): a surface surrounding an area
surrounds its children, so it is carried down unclassified; each edge is evaluated at two
corners (the largest and smallest of the monotone edge function) instead of four; a
one-pixel area with one sample is classified by its sample; each candidate is classified
against the four children at once, the loads and edge products shared (the same
floating-point values, so the same relations), only against the child its sample box meets
when it meets one; a child that stops at once (no surface, one, or a one-sample pixel) is
visited without a stack entry; condition 3 is only tried where a surface surrounds the
area. The quadtree, and so the explain record and the counters, is the one the plain
definitions give.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import edge_setup
from renderlab.raster.setup import canonical_area2, sample_bbox
from renderlab.raster.triangles import fragments_from_ids, triangle_list
from renderlab.registry import Method
from renderlab.tolerances import TOL

__all__ = ["area_subdivision", "classify_triangle", "OUTSIDE", "OVERLAPPING", "INSIDE",
           "SURROUNDING", "RELATION_NAMES", "STOP_CONDITIONS"]

#: The four relationships of a surface to an area (course section 5).
OUTSIDE, OVERLAPPING, INSIDE, SURROUNDING = 0, 1, 2, 3
RELATION_NAMES = ("outside", "overlapping", "inside", "surrounding")
#: Keys of ``stats['areas_by_stop_condition']``: conditions 1, 2, 3 and the pixel level.
STOP_CONDITIONS = ("all_outside", "single_surface", "surrounding_obscures", "pixel")

_ULP = 2.0 ** -52
#: Absolute slack added to the depth comparison of condition 3 (NDC units,
#: ``TOL.obscure_depth_slack``).
_ZSLACK = TOL.obscure_depth_slack


@njit(cache=True, parallel=True)
def _setup(xy, z, offsets, width, height, E, TL, inva, box, plane, zmin, zerr, valid):
    """Per-triangle edge functions, sample boxes and depth planes.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners.
    z : (m, 3) float64
        NDC z of the corners.
    offsets : (S, 2) float64
    width, height : int
    E : (m, 3, 4) float64
        Out: edge k (opposite corner k): A, B, ox, oy of ``E = A (py - oy) - B (px - ox)``.
    TL : (m, 3) bool
        Out: top-left flag of each edge.
    inva : (m,) float64
        Out: 1 / (2 |area|).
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
        Out: False for zero-area triangles and those with no sample in the image.
    """
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    m = xy.shape[0]
    dimg = float(max(width, height)) + 2.0
    for t in prange(m):
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
        area = canonical_area2(x0, y0, x1, y1, x2, y2)
        valid[t] = False
        if area == 0.0 or not np.isfinite(area):
            continue
        sign = 1.0 if area > 0.0 else -1.0
        ia = 1.0 / (sign * area)
        inva[t] = ia
        a0, b0, ox0, oy0, t0 = edge_setup(x1, y1, x2, y2, sign)
        a1, b1, ox1, oy1, t1 = edge_setup(x2, y2, x0, y0, sign)
        a2, b2, ox2, oy2, t2 = edge_setup(x0, y0, x1, y1, sign)
        E[t, 0, 0], E[t, 0, 1], E[t, 0, 2], E[t, 0, 3], TL[t, 0] = a0, b0, ox0, oy0, t0
        E[t, 1, 0], E[t, 1, 1], E[t, 1, 2], E[t, 1, 3], TL[t, 1] = a1, b1, ox1, oy1, t1
        E[t, 2, 0], E[t, 2, 1], E[t, 2, 2], E[t, 2, 3], TL[t, 2] = a2, b2, ox2, oy2, t2
        xmn, xmx = min(x0, min(x1, x2)), max(x0, max(x1, x2))
        ymn, ymx = min(y0, min(y1, y2)), max(y0, max(y1, y2))
        i0, i1, j0, j1 = sample_bbox(xmn, xmx, ymn, ymx, oxmin, oxmax, oymin, oymax,
                                     width, height)
        box[t, 0], box[t, 1], box[t, 2], box[t, 3] = i0, i1, j0, j1
        if i0 > i1 or j0 > j1:
            continue
        valid[t] = True
        gx = -(b0 * z0 + b1 * z1 + b2 * z2) * ia
        gy = (a0 * z0 + a1 * z1 + a2 * z2) * ia
        plane[t, 0], plane[t, 1], plane[t, 2], plane[t, 3], plane[t, 4] = z0, gx, gy, x0, y0
        zmin[t] = min(z0, min(z1, z2))
        zabs = max(abs(z0), max(abs(z1), abs(z2)))
        d = dimg + max(xmx - xmn, ymx - ymn)
        coef = (abs(a0) + abs(b0) + abs(a1) + abs(b1) + abs(a2) + abs(b2)) * d * ia
        zerr[t] = 64.0 * _ULP * (coef + 3.0) * (zabs + (abs(gx) + abs(gy)) * d + 1.0)


@njit(cache=True)
def _inside(E, TL, t, px, py):
    """The depth buffer's inside test of sample (px, py) against triangle t."""
    e0 = E[t, 0, 0] * (py - E[t, 0, 3]) - E[t, 0, 1] * (px - E[t, 0, 2])
    e1 = E[t, 1, 0] * (py - E[t, 1, 3]) - E[t, 1, 1] * (px - E[t, 1, 2])
    e2 = E[t, 2, 0] * (py - E[t, 2, 3]) - E[t, 2, 1] * (px - E[t, 2, 2])
    return (((e0 > 0.0) | ((e0 == 0.0) & TL[t, 0]))
            & ((e1 > 0.0) | ((e1 == 0.0) & TL[t, 1]))
            & ((e2 > 0.0) | ((e2 == 0.0) & TL[t, 2])))


@njit(cache=True)
def _edge_in(E, TL, t, k, px, py):
    e = E[t, k, 0] * (py - E[t, k, 3]) - E[t, k, 1] * (px - E[t, k, 2])
    return (e > 0.0) | ((e == 0.0) & TL[t, k])


@njit(cache=True)
def _classify(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1):
    """Relation of triangle t to the area of pixels [i0, i1] x [j0, j1].

    ``cx0, cx1, cy0, cy1`` are the area's extreme sample coordinates (its sample bbox).
    Returns OUTSIDE, OVERLAPPING, INSIDE or SURROUNDING.
    """
    bi0, bi1, bj0, bj1 = box[t, 0], box[t, 1], box[t, 2], box[t, 3]
    # separating axes x and y: the rasterizer never looks outside the sample bbox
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
    if allin and bi0 <= i0 and bi1 >= i1 and bj0 <= j0 and bj1 >= j1:
        return SURROUNDING
    if bi0 >= i0 and bi1 <= i1 and bj0 >= j0 and bj1 <= j1:
        return INSIDE
    return OVERLAPPING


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
def _classify_all(E, TL, box, valid, offsets, i0, i1, j0, j1, out):
    """Relation of every triangle to one area (for tests): out (m,) int8."""
    cx0 = j0 + offsets[:, 0].min()
    cx1 = j1 + offsets[:, 0].max()
    cy0 = i0 + offsets[:, 1].min()
    cy1 = i1 + offsets[:, 1].max()
    for t in range(E.shape[0]):
        out[t] = _classify(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1) \
            if valid[t] else OUTSIDE


@njit(cache=True)
def _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, cond):
    """Recording: the leaf's top-left pixel (``i0 * W + j0``) and its stop condition on every
    pixel of the leaf; nothing when the record arrays are empty (a plain render)."""
    if leaf_at.shape[0] == 0:
        return
    w = leaf_at.shape[1]
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            leaf_at[i, j] = i0 * w + j0
            leaf_cond[i, j] = cond


@njit(cache=True)
def _offset_bounds(offsets):
    """(oxmin, oxmax, oymin, oymax) of the sample offsets (S, 2): an area's extreme
    sample coordinates are its pixel bounds plus these."""
    return (offsets[:, 0].min(), offsets[:, 0].max(), offsets[:, 1].min(),
            offsets[:, 1].max())


@njit(cache=True, inline="always")
def _obscuring(pool_t, pool_r, start, top_sur, top, plane, zmin, zerr, cx0, cx1, cy0, cy1):
    """Condition 3: the surrounding surface of the area's list ``pool_t[start:top]``
    (looked for in ``[start, top_sur)``) nearer than every other one over the area, whose
    sample box corners are ``cx0..cx1`` x ``cy0..cy1``; -1 when there is none."""
    best = -1
    bestz = np.inf
    for q in range(start, top_sur):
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


@njit(cache=True, inline="always")
def _resolve_pixel(E, TL, inva, z, offsets, pool_t, start, top, i0, j0, ids):
    """Each sample of pixel (i0, j0) by depth among ``pool_t[start:top]``, as the depth
    buffer does (nearest wins, the first listed on ties), into ``ids[i0, j0]``."""
    for k in range(offsets.shape[0]):
        px = j0 + offsets[k, 0]
        py = i0 + offsets[k, 1]
        bz = np.inf
        bt = -1
        for q in range(start, top):
            t = pool_t[q]
            e0 = E[t, 0, 0] * (py - E[t, 0, 3]) - E[t, 0, 1] * (px - E[t, 0, 2])
            e1 = E[t, 1, 0] * (py - E[t, 1, 3]) - E[t, 1, 1] * (px - E[t, 1, 2])
            e2 = E[t, 2, 0] * (py - E[t, 2, 3]) - E[t, 2, 1] * (px - E[t, 2, 2])
            ins = (((e0 > 0.0) | ((e0 == 0.0) & TL[t, 0]))
                   & ((e1 > 0.0) | ((e1 == 0.0) & TL[t, 1]))
                   & ((e2 > 0.0) | ((e2 == 0.0) & TL[t, 2])))
            if ins:
                zz = (e0 * z[t, 0] + e1 * z[t, 1] + e2 * z[t, 2]) * inva[t]
                if zz < bz:
                    bz = zz
                    bt = t
        ids[i0, j0, k] = bt


@njit(cache=True)
def _visit(E, TL, inva, z, box, plane, zmin, zerr, offsets, ob, i0, i1, j0, j1, pool_t,
           pool_r, start, n, ids, counters, leaf_at, leaf_cond):
    """Visit one area whose candidates are ``pool_t[start:start + n]`` (relations in
    ``pool_r``): apply the three stop conditions, and at a single pixel resolve each sample
    by depth. Counts the visit and its outcome in ``counters`` (see :func:`_dfs`); returns
    True when the area is finished, False when it is to be subdivided. ``ob``: the offset
    bounds of :func:`_offset_bounds`."""
    S = offsets.shape[0]
    top = start + n
    counters[0] += 1
    # condition 1: all surfaces outside -> background (ids already -1)
    if n == 0:
        counters[1] += 1
        _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 0)
        return True
    cx0, cx1 = j0 + ob[0], j1 + ob[1]
    cy0, cy1 = i0 + ob[2], i1 + ob[3]
    # condition 2: a single surface in the area -> its own coverage, no depth
    if n == 1:
        t = pool_t[start]
        if pool_r[start] == SURROUNDING:
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    for k in range(S):
                        ids[i, j, k] = t
        else:
            for i in range(max(i0, box[t, 0]), min(i1, box[t, 1]) + 1):
                for j in range(max(j0, box[t, 2]), min(j1, box[t, 3]) + 1):
                    for k in range(S):
                        if _inside(E, TL, t, j + offsets[k, 0], i + offsets[k, 1]):
                            ids[i, j, k] = t
        counters[2] += 1
        _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 1)
        return True
    # condition 3: a surrounding surface nearer than every other one over the area
    best = _obscuring(pool_t, pool_r, start, top, top, plane, zmin, zerr, cx0, cx1, cy0, cy1)
    if best >= 0:
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(S):
                    ids[i, j, k] = best
        counters[3] += 1
        _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 2)
        return True
    # a single pixel: resolve each sample by depth, as the depth buffer does
    if i0 == i1 and j0 == j1:
        _resolve_pixel(E, TL, inva, z, offsets, pool_t, start, top, i0, j0, ids)
        counters[4] += 1
        _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 3)
        return True
    counters[5] += 1
    return False


@njit(cache=True)
def _child_rect(c, i0, i1, j0, j1):
    """Rows and columns of child c (0..3, row-major) of an area: a0, a1, b0, b1 (empty
    when a0 > a1 or b0 > b1: a side of one pixel is split in two only along the other)."""
    im = (i0 + i1) // 2
    jm = (j0 + j1) // 2
    a0 = i0 if c < 2 else im + 1
    a1 = im if c < 2 else i1
    b0 = j0 if c % 2 == 0 else jm + 1
    b1 = jm if c % 2 == 0 else j1
    return a0, a1, b0, b1


@njit(cache=True, inline="always")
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
    # largest at the smallest x when b > 0, at the largest y when a > 0 (as _classify)
    if b > 0.0:
        hl, ll, hr, lr = bx0, bx1, bx2, bx3
    else:
        hl, ll, hr, lr = bx1, bx0, bx3, bx2
    if a > 0.0:
        ht, lt, hb, lb = ay1, ay0, ay3, ay2
    else:
        ht, lt, hb, lb = ay0, ay1, ay2, ay3
    e0h, e0l = ht - hl, lt - ll
    e1h, e1l = ht - hr, lt - lr
    e2h, e2l = hb - hl, lb - ll
    e3h, e3l = hb - hr, lb - lr
    return ((e0h > 0.0) | ((e0h == 0.0) & tl), (e0l > 0.0) | ((e0l == 0.0) & tl),
            (e1h > 0.0) | ((e1h == 0.0) & tl), (e1l > 0.0) | ((e1l == 0.0) & tl),
            (e2h > 0.0) | ((e2h == 0.0) & tl), (e2l > 0.0) | ((e2l == 0.0) & tl),
            (e3h > 0.0) | ((e3h == 0.0) & tl), (e3l > 0.0) | ((e3l == 0.0) & tl))


@njit(cache=True, inline="always")
def _relation(hit, allin, hold, within):
    """The relation from :func:`_classify`'s tests: not separated (``hit``), every extreme
    sample inside every edge (``allin``), the sample box holds the area (``hold``) or lies
    within it (``within``). Branch-free: OUTSIDE 0, OVERLAPPING 1, INSIDE 2, SURROUNDING 3."""
    s = allin & hold
    return np.int8(hit) * (np.int8(1) + np.int8(within | s) + np.int8(s))


@njit(cache=True, inline="always")
def _children_relations(E, TL, box, t, i0, i1, j0, j1, im, jm, xs, ys):
    """Relations of triangle t to the four children of area [i0, i1] x [j0, j1] split at
    row ``im`` and column ``jm`` (children 0..3 row-major; a child that does not exist
    gets a meaningless value): :func:`_classify` of each child, with the loads and the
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
            eh = a * (hy - oy) - b * (hx - ox)
            el = a * (ly - oy) - b * (lx - ox)
            hit &= (eh > 0.0) | ((eh == 0.0) & tl)
            allin &= (el > 0.0) | ((el == 0.0) & tl)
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


@njit(cache=True, inline="always")
def _pixels_in(E, TL, box, t, i0, j0, im, jm, xs, ys):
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
        e0, e1, e2, e3 = at - bl, at - br, ab - bl, ab - br
        h0 &= (e0 > 0.0) | ((e0 == 0.0) & tl)
        h1 &= (e1 > 0.0) | ((e1 == 0.0) & tl)
        h2 &= (e2 > 0.0) | ((e2 == 0.0) & tl)
        h3 &= (e3 > 0.0) | ((e3 == 0.0) & tl)
    return (np.int8(h0) * np.int8(SURROUNDING), np.int8(h1) * np.int8(SURROUNDING),
            np.int8(h2) * np.int8(SURROUNDING), np.int8(h3) * np.int8(SURROUNDING))


@njit(cache=True)
def _dfs(E, TL, inva, z, box, plane, zmin, zerr, offsets, i0r, i1r, j0r, j1r, cand_t, cand_r,
         ids, counts, leaf_at, leaf_cond):
    """Warnock's subdivision of one area, depth first with an explicit stack.

    Parameters
    ----------
    E, TL, inva, box, plane, zmin, zerr
        From :func:`_setup`.
    z : (m, 3) float64
        NDC z of the corners.
    offsets : (S, 2) float64
    i0r, i1r, j0r, j1r : int
        The area (pixel rows and columns, inclusive).
    cand_t : (n,) int32
        Triangles not outside the area, ascending (submission order).
    cand_r : (n,) int8
        Their relation to the area.
    ids : (H, W, S) int32
        Out (pre-filled with -1): visible triangle per sample.
    counts : (6,) int64
        Out, accumulated: areas visited, stopped by condition 1, 2, 3, at a pixel,
        subdivided (counted locally and added at the end: threads write to neighbouring
        rows).
    leaf_at, leaf_cond : (H, W) int32, (H, W) int8, or both (0, 0)
        Recording (``renderlab explain``): out, per pixel, the top-left pixel index
        ``i0 * W + j0`` of the leaf area holding it and the index in ``STOP_CONDITIONS`` of
        the condition that ended it. Empty: nothing recorded.

    Notes
    -----
    A subdivided area's candidates are classified against its four children in one pass
    (:func:`_children_relations`: :func:`_classify` of each child, loads and edge products
    shared; :func:`_pixels_in` when the children are one-sample pixels), each child's list
    going to its own slot of n entries above the parent's list (slot 3 - c for child c; the
    slots of a path take at most 4 n0 per level, as contiguous lists would). A child with fewer than two candidates, or one
    pixel with one sample, is visited as soon as its list is made (condition 1 or 2, or
    a pixel always stops), without a stack entry. With one sample, :func:`_classify` of a
    one-pixel area is SURROUNDING when the sample is inside, OUTSIDE otherwise (its four
    extreme samples coincide, and the box test puts the pixel in the sample box). Each
    stack entry carries how many of its list surround it, so condition 3 is only tried
    where one does. The order in which areas are visited differs from a plain depth-first
    walk; every area writes its own samples only, so ids, counters and the record do not
    depend on it.
    """
    S = offsets.shape[0]
    oxmin, oxmax, oymin, oymax = _offset_bounds(offsets)
    ob = (oxmin, oxmax, oymin, oymax)
    counters = np.zeros(6, np.int64)
    n0 = cand_t.shape[0]
    # Sizes fixed up front (no reallocation in the loop: that costs reference counting on
    # every pass). Each subdivision halves the longer side, so an area is at most
    # ``levels`` subdivisions above a pixel; the pool holds the root list plus, per level
    # of the current path, the children's lists (at most 4 times the parent's, itself at
    # most n0), and the stack at most 4 entries per level. np.empty reserves the pool
    # without touching it: memory follows the lists actually made.
    levels = 1
    while (1 << (levels - 1)) < max(i1r - i0r + 1, j1r - j0r + 1):
        levels += 1
    pool_t = np.empty(n0 * (4 * levels + 1) + 4, np.int32)
    pool_r = np.empty(n0 * (4 * levels + 1) + 4, np.int8)
    pool_t[:n0] = cand_t
    pool_r[:n0] = cand_r
    # i0, i1, j0, j1, list start, length, how many of the list surround the area
    stack = np.empty((4 * levels + 4, 7), np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = i0r, i1r, j0r, j1r
    stack[0, 4], stack[0, 5] = 0, n0
    stack[0, 6] = 0
    for q in range(n0):
        stack[0, 6] += cand_r[q] == SURROUNDING
    sp = 1
    while sp > 0:
        sp -= 1
        i0, i1, j0, j1 = stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3]
        start, n, nsur = stack[sp, 4], stack[sp, 5], stack[sp, 6]
        top = start + n
        # the visit, as _visit, written out: a call with these many array arguments costs
        # reference counting on each, more than the visit itself
        counters[0] += 1
        # condition 1: all surfaces outside -> background (ids already -1)
        if n == 0:
            counters[1] += 1
            if leaf_at.shape[0]:
                _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 0)
            continue
        cx0, cx1 = j0 + ob[0], j1 + ob[1]
        cy0, cy1 = i0 + ob[2], i1 + ob[3]
        # condition 2: a single surface in the area -> its own coverage, no depth
        if n == 1:
            t = pool_t[start]
            if pool_r[start] == SURROUNDING:
                for i in range(i0, i1 + 1):
                    for j in range(j0, j1 + 1):
                        for k in range(S):
                            ids[i, j, k] = t
            else:
                for i in range(max(i0, box[t, 0]), min(i1, box[t, 1]) + 1):
                    for j in range(max(j0, box[t, 2]), min(j1, box[t, 3]) + 1):
                        for k in range(S):
                            if _inside(E, TL, t, j + offsets[k, 0], i + offsets[k, 1]):
                                ids[i, j, k] = t
            counters[2] += 1
            if leaf_at.shape[0]:
                _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 1)
            continue
        # condition 3: a surrounding surface nearer than every other one over the area
        best = _obscuring(pool_t, pool_r, start, top if nsur > 0 else start, top, plane,
                          zmin, zerr, cx0, cx1, cy0, cy1)
        if best >= 0:
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    for k in range(S):
                        ids[i, j, k] = best
            counters[3] += 1
            if leaf_at.shape[0]:
                _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 2)
            continue
        # a single pixel: resolve each sample by depth, as the depth buffer does
        if i0 == i1 and j0 == j1:
            _resolve_pixel(E, TL, inva, z, offsets, pool_t, start, top, i0, j0, ids)
            counters[4] += 1
            if leaf_at.shape[0]:
                _mark_leaf(leaf_at, leaf_cond, i0, i1, j0, j1, 3)
            continue
        counters[5] += 1
        # subdivide into four (two where a side is one pixel): each candidate is classified
        # against all four children at once (:func:`_children_relations`), into one list
        # slot of n entries per child above the parent's list (slot 3 - c for child c);
        # children are pushed last-first, so the top of the stack owns the topmost list
        im = (i0 + i1) // 2
        jm = (j0 + j1) // 2
        xs = (j0 + oxmin, jm + oxmax, jm + 1 + oxmin, j1 + oxmax)
        ys = (i0 + oymin, im + oymax, im + 1 + oymin, i1 + oymax)
        n0c = n1c = n2c = n3c = 0
        # children all one-sample pixels: classified by their samples (:func:`_pixels_in`)
        pix = S == 1 and i1 - i0 <= 1 and j1 - j0 <= 1
        u0 = u1 = u2 = u3 = 0
        s3 = top
        s2 = s3 + n
        s1 = s2 + n
        s0 = s1 + n
        for q in range(start, top):
            t = pool_t[q]
            if pool_r[q] == SURROUNDING:
                # a surface surrounding the parent surrounds the child: the edge functions
                # are monotone in the sample coordinates, so the child's extreme samples,
                # within the parent's, are inside every edge too, and the sample box
                # holds the parent
                r0 = r1 = r2 = r3 = np.int8(SURROUNDING)
            elif pix:
                r0, r1, r2, r3 = _pixels_in(E, TL, box, t, i0, j0, im, jm, xs, ys)
            else:
                r0, r1, r2, r3 = _children_relations(E, TL, box, t, i0, i1, j0, j1, im, jm,
                                                     xs, ys)
            # written unconditionally, kept when not outside (no branch to mispredict)
            pool_t[s0 + n0c] = t
            pool_r[s0 + n0c] = r0
            n0c += r0 != OUTSIDE
            u0 += r0 == SURROUNDING
            pool_t[s1 + n1c] = t
            pool_r[s1 + n1c] = r1
            n1c += r1 != OUTSIDE
            u1 += r1 == SURROUNDING
            pool_t[s2 + n2c] = t
            pool_r[s2 + n2c] = r2
            n2c += r2 != OUTSIDE
            u2 += r2 == SURROUNDING
            pool_t[s3 + n3c] = t
            pool_r[s3 + n3c] = r3
            n3c += r3 != OUTSIDE
            u3 += r3 == SURROUNDING
        for c in range(3, -1, -1):
            a0 = i0 if c < 2 else im + 1
            a1 = im if c < 2 else i1
            b0 = j0 if c % 2 == 0 else jm + 1
            b1 = jm if c % 2 == 0 else j1
            if a0 > a1 or b0 > b1:
                continue
            if c == 0:
                cstart, nc, ns = s0, n0c, u0
            elif c == 1:
                cstart, nc, ns = s1, n1c, u1
            elif c == 2:
                cstart, nc, ns = s2, n2c, u2
            else:
                cstart, nc, ns = s3, n3c, u3
            if a0 == a1 and b0 == b1 and S == 1:
                # a one-pixel child with one sample: the four extreme samples coincide, so
                # its relations are SURROUNDING (sample inside) or OUTSIDE; visited at once
                # (a pixel always stops), without a stack entry
                if nc < 2:
                    # condition 1 or 2, without a branch on which: the slot's first entry
                    # is written (the parent has candidates), ids hold -1 already
                    counters[0] += 1
                    counters[1] += nc == 0
                    counters[2] += nc == 1
                    v = pool_t[cstart]
                    ids[a0, b0, 0] = v if nc == 1 else -1
                    if leaf_at.shape[0]:
                        _mark_leaf(leaf_at, leaf_cond, a0, a1, b0, b1, 1 - (nc == 0))
                else:
                    _visit(E, TL, inva, z, box, plane, zmin, zerr, offsets, ob, a0, a1, b0,
                           b1, pool_t, pool_r, cstart, nc, ids, counters, leaf_at, leaf_cond)
                continue
            if nc < 2:
                # conditions 1 and 2 at once, without a stack entry
                counters[0] += 1
                if nc == 0:
                    counters[1] += 1
                    if leaf_at.shape[0]:
                        _mark_leaf(leaf_at, leaf_cond, a0, a1, b0, b1, 0)
                    continue
                t = pool_t[cstart]
                if ns:
                    for i in range(a0, a1 + 1):
                        for j in range(b0, b1 + 1):
                            for k in range(S):
                                ids[i, j, k] = t
                else:
                    for i in range(max(a0, box[t, 0]), min(a1, box[t, 1]) + 1):
                        for j in range(max(b0, box[t, 2]), min(b1, box[t, 3]) + 1):
                            for k in range(S):
                                if _inside(E, TL, t, j + offsets[k, 0], i + offsets[k, 1]):
                                    ids[i, j, k] = t
                counters[2] += 1
                if leaf_at.shape[0]:
                    _mark_leaf(leaf_at, leaf_cond, a0, a1, b0, b1, 1)
                continue
            stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = a0, a1, b0, b1
            stack[sp, 4], stack[sp, 5], stack[sp, 6] = cstart, nc, ns
            sp += 1
    for c in range(6):
        counts[c] += counters[c]


@njit(cache=True)
def _candidates(E, TL, box, valid, offsets, i0, i1, j0, j1, tris):
    """Triangles of ``tris`` (ascending) not outside an area, and their relations."""
    cx0, cx1 = j0 + offsets[:, 0].min(), j1 + offsets[:, 0].max()
    cy0, cy1 = i0 + offsets[:, 1].min(), i1 + offsets[:, 1].max()
    out_t = np.empty(tris.shape[0], np.int32)
    out_r = np.empty(tris.shape[0], np.int8)
    n = 0
    for q in range(tris.shape[0]):
        t = tris[q]
        if valid[t]:
            r = _classify(E, TL, box, t, i0, i1, j0, j1, cx0, cx1, cy0, cy1)
            if r != OUTSIDE:
                out_t[n] = t
                out_r[n] = r
                n += 1
    return out_t[:n], out_r[:n]


#: The first levels of the subdivision are run level by level, each area's candidates
#: classified in parallel; the areas still to do at this level (at most 4**_PAR_LEVEL) are
#: then processed in parallel, each depth first.
_PAR_LEVEL = 3


@njit(cache=True, parallel=True)
def _warnock(E, TL, inva, z, box, plane, zmin, zerr, valid, offsets, width, height, ids,
             counters, leaf_at, leaf_cond):
    """Warnock's subdivision of the whole viewport.

    The first ``_PAR_LEVEL`` levels are visited breadth first: each area is visited
    (:func:`_visit`) and the candidate lists of its children are classified in parallel
    over the parent's list. The areas left at level ``_PAR_LEVEL`` are independent
    (disjoint pixels); each is subdivided depth first (:func:`_dfs`) in parallel, starting
    from the candidate list the top levels passed down to it.

    Parameters
    ----------
    E, TL, inva, box, plane, zmin, zerr, valid
        From :func:`_setup`.
    z : (m, 3) float64
    offsets : (S, 2) float64
    width, height : int
    ids : (H, W, S) int32
        Out (pre-filled with -1).
    counters : (6,) int64
        Out: see :func:`_dfs`.
    leaf_at, leaf_cond : (H, W) int32, (H, W) int8, or (0, 0)
        Out when non-empty: see :func:`_dfs`.
    """
    m = E.shape[0]
    ob = _offset_bounds(offsets)
    cx0, cx1 = offsets[:, 0].min(), width - 1 + offsets[:, 0].max()
    cy0, cy1 = offsets[:, 1].min(), height - 1 + offsets[:, 1].max()
    rel = np.empty(m, np.int8)
    for t in prange(m):
        rel[t] = _classify(E, TL, box, t, 0, height - 1, 0, width - 1, cx0, cx1, cy0, cy1) \
            if valid[t] else OUTSIDE
    n0 = 0
    for t in range(m):
        n0 += rel[t] != OUTSIDE
    pool_t = np.empty(n0, np.int32)
    pool_r = np.empty(n0, np.int8)
    q = 0
    for t in range(m):
        if rel[t] != OUTSIDE:
            pool_t[q] = t
            pool_r[q] = rel[t]
            q += 1
    areas = np.empty((1, 6), np.int64)       # i0, i1, j0, j1, list start, length
    areas[0, 0], areas[0, 1], areas[0, 2], areas[0, 3] = 0, height - 1, 0, width - 1
    areas[0, 4], areas[0, 5] = 0, n0
    for _level in range(_PAR_LEVEL):
        na = areas.shape[0]
        go = np.zeros(na, np.bool_)
        total = 0
        for a in range(na):
            go[a] = not _visit(E, TL, inva, z, box, plane, zmin, zerr, offsets, ob, areas[a, 0],
                               areas[a, 1], areas[a, 2], areas[a, 3], pool_t, pool_r,
                               areas[a, 4], areas[a, 5], ids, counters, leaf_at, leaf_cond)
            if go[a]:
                total += areas[a, 5]
        # relations of each parent's candidates to its four children (-1: no such child),
        # all parents' candidates in one parallel loop
        crel = np.empty((total, 4), np.int8)
        src = np.empty(total, np.int64)          # pool index of each entry
        own = np.empty(total, np.int64)          # its parent area
        nareas = 0
        base = 0
        for a in range(na):
            if not go[a]:
                continue
            for q in range(areas[a, 5]):
                src[base + q] = areas[a, 4] + q
                own[base + q] = a
            for c in range(4):
                a0, a1, b0, b1 = _child_rect(c, areas[a, 0], areas[a, 1], areas[a, 2],
                                             areas[a, 3])
                nareas += a0 <= a1 and b0 <= b1
            base += areas[a, 5]
        for q in prange(total):
            a = own[q]
            r0 = pool_r[src[q]]
            t = pool_t[src[q]]
            i0, i1, j0, j1 = areas[a, 0], areas[a, 1], areas[a, 2], areas[a, 3]
            im = (i0 + i1) // 2
            jm = (j0 + j1) // 2
            if r0 == SURROUNDING:
                c0 = c1 = c2 = c3 = np.int8(SURROUNDING)
            else:
                c0, c1, c2, c3 = _children_relations(
                    E, TL, box, t, i0, i1, j0, j1, im, jm,
                    (j0 + ob[0], jm + ob[1], jm + 1 + ob[0], j1 + ob[1]),
                    (i0 + ob[2], im + ob[3], im + 1 + ob[2], i1 + ob[3]))
            # -1: no such child (a side of one pixel is split in two only along the other)
            crel[q, 0] = c0
            crel[q, 1] = c1 if j1 > j0 else -1
            crel[q, 2] = c2 if i1 > i0 else -1
            crel[q, 3] = c3 if i1 > i0 and j1 > j0 else -1
        # the children's lists, in area order then child order
        ntot = 0
        for q in range(total):
            for c in range(4):
                ntot += crel[q, c] > 0
        nxt_t = np.empty(ntot, np.int32)
        nxt_r = np.empty(ntot, np.int8)
        nxt = np.empty((nareas, 6), np.int64)
        k = 0
        top = 0
        base = 0
        for a in range(na):
            if not go[a]:
                continue
            i0, i1, j0, j1, start, n = (areas[a, 0], areas[a, 1], areas[a, 2], areas[a, 3],
                                        areas[a, 4], areas[a, 5])
            for c in range(4):
                a0, a1, b0, b1 = _child_rect(c, i0, i1, j0, j1)
                if a0 > a1 or b0 > b1:
                    continue
                nxt[k, 0], nxt[k, 1], nxt[k, 2], nxt[k, 3], nxt[k, 4] = a0, a1, b0, b1, top
                for q in range(n):
                    r = crel[base + q, c]
                    if r > 0:
                        nxt_t[top] = pool_t[start + q]
                        nxt_r[top] = r
                        top += 1
                nxt[k, 5] = top - nxt[k, 4]
                k += 1
            base += n
        areas, pool_t, pool_r = nxt, nxt_t, nxt_r
    ntask = areas.shape[0]
    # even-numbered areas first, then odd ones: prange hands each thread a contiguous
    # block, which then spans the whole image rather than one part of it
    order = np.concatenate((np.arange(0, ntask, 2), np.arange(1, ntask, 2)))
    part = np.zeros((max(ntask, 1), 6), np.int64)
    for kk in prange(ntask):
        k = order[kk]
        s, n = areas[k, 4], areas[k, 5]
        _dfs(E, TL, inva, z, box, plane, zmin, zerr, offsets, areas[k, 0], areas[k, 1],
             areas[k, 2], areas[k, 3], pool_t[s:s + n], pool_r[s:s + n], ids, part[k],
             leaf_at, leaf_cond)
    for k in range(ntask):
        for c in range(6):
            counters[c] += part[k, c]


def _prepare(tris):
    """Run :func:`_setup` on a TriangleList; returns its arrays as a tuple."""
    m = len(tris)
    E = np.zeros((m, 3, 4))
    TL = np.zeros((m, 3), np.bool_)
    inva = np.zeros(m)
    box = np.zeros((m, 4), np.int64)
    plane = np.zeros((m, 5))
    zmin = np.zeros(m)
    zerr = np.zeros(m)
    valid = np.zeros(m, np.bool_)
    if m:
        _setup(tris.xy, tris.z, tris.offsets, tris.width, tris.height, E, TL, inva, box,
               plane, zmin, zerr, valid)
    return E, TL, inva, box, plane, zmin, zerr, valid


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
    E = np.zeros((1, 3, 4))
    TL = np.zeros((1, 3), np.bool_)
    inva, zmin, zerr = np.zeros(1), np.zeros(1), np.zeros(1)
    box = np.zeros((1, 4), np.int64)
    plane = np.zeros((1, 5))
    valid = np.zeros(1, np.bool_)
    _setup(xy, np.zeros((1, 3)), off, width, height, E, TL, inva, box, plane, zmin, zerr,
           valid)
    out = np.zeros(1, np.int8)
    i0, i1, j0, j1 = (int(v) for v in area)
    _classify_all(E, TL, box, valid, off, i0, i1, j0, j1, out)
    return RELATION_NAMES[int(out[0])]


def area_subdivision(geometry, camera, front_mask=None, samples: int = 1,
                     record: dict | None = None) -> FragmentBuffer:
    """Render visibility by area subdivision (Warnock's algorithm).

    Parameters
    ----------
    geometry : Geometry
        World-space mesh: ``vertices`` (nv, 3), ``faces`` (nf, 3).
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces to keep (back-face culling done by the caller); None keeps every face.
    samples : int
        Samples per pixel (``raster.samples.SUPPORTED_SAMPLES``). Areas are pixel
        rectangles; at a single pixel each sample is resolved.
    record : dict, optional
        ``renderlab explain`` (``render(record=True)``): filled with the quadtree's leaves
        as two (H, W) maps, ``leaf_at`` int32 (top-left pixel ``i0 * W + j0`` of the leaf
        holding each pixel) and ``leaf_cond`` int8 (index in ``STOP_CONDITIONS`` of the
        condition that ended it). None: nothing recorded.

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2), equal to the depth
        buffer's (``prim`` on every sample). ``stats`` adds ``method`` ('area_subdivision'),
        ``areas_visited`` (areas popped from the subdivision stack, the whole viewport
        included), ``areas_subdivided`` and ``areas_by_stop_condition``, a dict of counts
        keyed by ``STOP_CONDITIONS``: 'all_outside' (condition 1), 'single_surface'
        (condition 2), 'surrounding_obscures' (condition 3), 'pixel' (resolved per sample).
        With one sample per pixel a one-pixel area holds only surrounding triangles, so
        condition 3 settles it unless two depths are within rounding of each other; the
        'pixel' count is then usually 0.
    """
    tris = triangle_list(geometry, camera, front_mask, samples)
    h, w, s = tris.height, tris.width, len(tris.offsets)
    ids = np.full((h, w, s), -1, np.int32)
    counters = np.zeros(6, np.int64)
    E, TL, inva, box, plane, zmin, zerr, valid = _prepare(tris)
    shape = (h, w) if record is not None else (0, 0)
    leaf_at = np.full(shape, -1, np.int32)
    leaf_cond = np.full(shape, -1, np.int8)
    if h * w:
        _warnock(E, TL, inva, np.ascontiguousarray(tris.z), box, plane, zmin, zerr, valid,
                 tris.offsets, w, h, ids, counters, leaf_at, leaf_cond)
    if record is not None:
        record.update(leaf_at=leaf_at, leaf_cond=leaf_cond)
    stats = {
        "method": "area_subdivision",
        "areas_visited": int(counters[0]),
        "areas_subdivided": int(counters[5]),
        "areas_by_stop_condition": {k: int(counters[1 + i])
                                    for i, k in enumerate(STOP_CONDITIONS)},
    }
    # ids is this call's scratch: its storage becomes prim
    return fragments_from_ids(tris, ids, stats, reuse_ids=True)


METHOD = Method("area_subdivision", "visibility", area_subdivision,
                "area subdivision (Warnock): split the view until each area is "
                "simple (section 5.1, method 5)", produces=frozenset({"record"}),
                figures=("quadtree",), explain="renderlab.explain.area_subdivision")


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
