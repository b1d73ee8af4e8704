"""The depth-sorting method's compiled path (course section 5.1.5): the order of
:mod:`.reference`, found faster.

The course: sort the surfaces by decreasing depth, then scan-convert them in that order,
farthest first, each covering what was painted before; a surface ``S`` whose depth extent
overlaps another ``S'`` needs further comparisons before it may be painted, and surfaces that
intersect (or overlap cyclically) defeat a plain sort.

What the kernel does (Newell, Newell and Sancha's version of it), the steps of
:func:`_paint_order` (sort: ``_sorted_rows``; the front surface ``S`` and the first ``S'``
that blocks it: ``_blocker_on_stack``, ``_blocker_in_tiles`` / ``_blocker_in_list``, each
comparison through ``_compare_and_tie``; the swap; the split: ``_split_cycle``) and
:func:`paint`:

1. Work on the culled and clipped screen-space triangles
   (:func:`renderlab.raster.triangles.triangle_list`): raster x, y and NDC z. NDC z is affine
   in screen space, so every triangle is a plane ``z = z0 + gx (x - x0) + gy (y - y0)`` and
   the viewer looks along +z from ``z = -inf``: "behind a plane" means a larger z than the
   plane at the same (x, y).
2. Sort by greatest depth: the triangle whose *farthest* corner is farthest comes first.
3. Take the first triangle ``S`` of the list and compare it with every other ``S'`` whose
   depth extent overlaps its own (the sorted list is walked only as far as that overlap
   goes). ``S`` may be painted before ``S'`` when one of these holds, cheapest first:

   1. the depth extents do not overlap (``S'`` entirely nearer; touching extents count,
      except between two triangles of one constant depth, which may be coplanar);
   2. the x extents do not overlap; 3. the y extents do not overlap (both as the pixel
      columns / rows whose samples the triangles may cover, so "no overlap" is exact);
   4. ``S`` is entirely behind the plane of ``S'``;
   5. ``S'`` is entirely in front of the plane of ``S``;
   6. the projections do not overlap (separating axis among the six edge normals; touching
      counts as separate: with the top-left rule no sample is covered by two triangles
      across a shared edge).

   When test 4 or 5 holds only because ``S`` and ``S'`` lie in one plane, the two tie
   wherever they overlap: the test then counts only if ``S`` comes from a later submitted
   face (or the same one), so that of coincident faces the first submitted is painted last.
   The painter's order is undefined for coplanar overlapping surfaces (z-fighting): when
   test 4 passes so for two triangles that lie in each other's plane (every corner within
   the tolerance, both ways) and whose projections overlap (test 6 fails), the pair is a
   *coplanar tie*, and the tie groups (connected sets of such pairs) are settled per
   sample at paint time (step 4).

   The surfaces ``S'`` are looked up through screen tiles (*binning*): each triangle of the
   sorted list is entered in the square tiles its sample box touches (side
   ``_tile_size``, about twice the median triangle), and ``S`` is compared only with the
   triangles sharing a tile with it, each tile walked in list order as far as the depth
   overlap goes; any other pair passes test 2 or 3, so the first ``S'`` that fails every
   test is the one the plain walk of the list would find, with far fewer comparisons
   (``tile=-1`` of ``_paint_order`` walks the whole list; the tests check they agree).
   Each triangle's walk as it would be with that triangle first and nothing moved is done
   beforehand for all of them in parallel (``_clean_scan``); while nothing is moved, a
   triangle all of whose comparisons passed there is painted at once with the counts
   found there (the same order, events and counters as walking it then).

   If every test fails, ``S'`` is moved to the front of the list (a *reorder*) and the
   comparisons start again with it. A triangle that has to be moved a second time shows a
   cycle (cyclic overlap, or interpenetration): the moved triangles form a chain at the
   front of the list, each moved because the one before it may not precede it, closed by
   the second move. With ``split=True`` one triangle of the closing pair is split by the
   other's plane (the one that strictly crosses it; when neither plane crosses the other,
   as in a cycle of three, by the line of an edge of the other in the image plane); if
   neither can be split (their order is then settled), a pair further along the chain is.
   The pieces are put back at the front of the list, ahead of the chain, which no longer
   holds: every triangle counts as unmoved again, so only fresh moves detect a cycle.
4. Paint: every triangle, in the final order, writes its index into every sample it covers
   with the depth buffer's own coverage rule (the raster core's table and inside test,
   :mod:`renderlab.raster.core`), later ones overwriting earlier ones, except on a
   sample already painted by a member of its own tie group: there it wins only if its
   source triangle's NDC z at the sample (:func:`renderlab.raster.core.depth_at`) is
   smaller, or equal and submitted first (:func:`renderlab.raster.core.nearer`). So
   coplanar overlaps give the depth buffer's z-fighting pattern bit for bit,
   deterministically (``tests/stress/test_coplanar.py``). Then
   :func:`~renderlab.raster.triangles.fragments_from_ids` gives the exact depth and
   perspective-correct barycentrics of the winner at each sample.

Split pieces
------------
A new corner on an edge ``a -> b`` at screen parameter ``t`` gets x, y, NDC z and 1/w
linearly in ``t`` (all screen-affine); its view depth and its barycentrics in the original
face are world-linear, so they use the perspective-correct parameter
``t' = t w_b / ((1 - t) w_a + t w_b)`` (``w`` = 1/w, the stored ``invw``). Pieces tile their
triangle exactly along the new edges (the new corner is computed once and shared), so the
only samples that can differ from the depth buffer lie within round-off (~1e-12 pixel) of a
split line or an original edge.

``split=False`` keeps the tests and reorders but never splits: a detected cycle is painted
in the order it stands (counted as ``unresolved``), which shows the failure cases.

Tolerances (:data:`renderlab.tolerances.TOL`): plane tests accept a corner within ``plane_side``
(relative to the magnitudes in the plane evaluation) of the plane, so triangles that share
corners (every mesh) are still ordered by tests 4 and 5; a wrong call inside that tolerance
only swaps surfaces whose depths at a sample agree to ~1e-10, a tie in practice (one
that lies in the other's plane but not the other way round, a triangle ~1e6 times
smaller than the other, is left to tests 4 and 5, not settled per sample). Test 6
accepts a corner within ``split_line`` (pixels) of the separating line, the tolerance below
which an edge-line split cuts nothing off: the corners pieces of different splits share are
computed separately and may differ by round-off, and such touching pieces would otherwise
overlap by ~1e-14 pixel, a cycle that no split can break.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from renderlab.raster.core import covers, depth_at, edge_inside, nearer, table_of
from renderlab.raster.setup import canonical_area2, triangle_sample_box
from renderlab.raster.triangles import TriangleList, fragments_from_ids, triangle_list
from renderlab.scene.normals import _find
from renderlab.tolerances import TOL

__all__ = ["run", "paint", "paint_ties", "fill_record", "TEST_NAMES"]

#: Record layout of one triangle (float64 row): x0 y0 x1 y1 x2 y2 | z0 z1 z2 | invw0..2 |
#: depth0..2 | bary (corner-major, 3 x 3). The walk keeps the first ``_W`` columns (what
#: the tests read) of every row in a narrower array of its own (``G`` in ``_paint_order``).
_Z, _W, _D, _B, _NC = 6, 9, 12, 15, 24
#: Plane-side tolerance (``TOL.plane_side``) and image-plane line tolerance of the
#: cycle-breaking split (``TOL.split_line``, pixels); aliases: kernels read globals only.
_PLANE_EPS = TOL.plane_side
_LINE_EPS = TOL.split_line
#: Counter slots filled by the sorting kernel.
_C_CMP, _C_REORD, _C_SPLIT, _C_UNRES, _C_GUARD, _C_PIECES, _C_PASS = 0, 1, 2, 3, 4, 5, 6
_C_TILE, _C_SORTED = 12, 13
_NCOUNT = 14
#: Event log of the sorting kernel (``record``): columns, kinds, and the cut of a split.
_NEV = 8
_EV_REORDER, _EV_SPLIT = 0, 1
_CUT_PLANE, _CUT_EDGE = 1, 2
#: The course's tests, in the order they are tried (``passed_*`` stats, events' "test").
TEST_NAMES = ("depth", "x", "y", "behind", "front", "projection")
#: ``_compare``'s result for test 4 passed by a coplanar overlapping pair (a tie).
_TIE = 7
#: Rows per band of the parallel paint.
_BAND_H = 8


@njit(cache=True)
def _derive(T, D, B, t, oxmin, oxmax, oymin, oymax, width, height):
    """Depth extent, plane gradient and sample box of triangle ``t``; False if it covers
    no sample (zero canonical area, as the rasterizer skips, or nothing on screen)."""
    return _derive_corners(T[t, 0], T[t, 1], T[t, 2], T[t, 3], T[t, 4], T[t, 5],
                           T[t, _Z], T[t, _Z + 1], T[t, _Z + 2], D, B, t,
                           oxmin, oxmax, oymin, oymax, width, height)


@njit(cache=True)
def _derive_corners(x0, y0, x1, y1, x2, y2, z0, z1, z2, D, B, t, oxmin, oxmax, oymin, oymax,
                    width, height):
    """:func:`_derive` from the corners' raster x, y and NDC z, into row ``t`` of D, B."""
    area = canonical_area2(x0, y0, x1, y1, x2, y2)
    D[t, 0] = min(z0, min(z1, z2))
    D[t, 1] = max(z0, max(z1, z2))
    if area == 0.0:
        return False
    D[t, 2] = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / area
    D[t, 3] = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / area
    i0, i1, j0, j1 = triangle_sample_box(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin, oymax,
                                         width, height)
    B[t, 0], B[t, 1], B[t, 2], B[t, 3] = i0, i1, j0, j1
    return i0 <= i1 and j0 <= j1


@njit(cache=True)
def _plane_dist(T, D, t, x, y, z):
    """(signed distance in z of (x, y, z) from the plane of ``t``: > 0 behind it, tolerance)."""
    dx = x - T[t, 0]
    dy = y - T[t, 1]
    a = D[t, 2] * dx
    b = D[t, 3] * dy
    zp = T[t, _Z] + a + b
    return z - zp, _PLANE_EPS * (1.0 + abs(T[t, _Z]) + abs(a) + abs(b) + abs(z))


@njit(cache=True)
def _separated(T, a, b):
    """True if an edge line of triangle ``a`` has all of ``b`` on its outer side (or on it,
    within the split-line tolerance: a corner that no edge-line split can cut off, such as
    a corner shared by pieces made by different splits, does not make an overlap)."""
    for e in range(3):
        i, j, k = e, (e + 1) % 3, (e + 2) % 3
        ax, ay = T[a, 2 * i], T[a, 2 * i + 1]
        dx, dy = T[a, 2 * j] - ax, T[a, 2 * j + 1] - ay
        # relative to the edge origin: shared corners give exactly 0
        sa = dx * (T[a, 2 * k + 1] - ay) - dy * (T[a, 2 * k] - ax)
        if sa == 0.0:
            continue
        tol = _LINE_EPS * (abs(dx) + abs(dy))
        out = True
        for v in range(3):
            sv = dx * (T[b, 2 * v + 1] - ay) - dy * (T[b, 2 * v] - ax)
            if (sa > 0.0 and sv > tol) or (sa < 0.0 and sv < -tol):
                out = False
                break
        if out:
            return True
    return False


@njit(cache=True)
def _coplanar_overlap(T, D, p, q):
    """True if ``q`` lies in the plane of ``p`` too (every corner within the tolerance; the
    caller knows ``p`` lies in ``q``'s) and their projections overlap (test 6 fails)."""
    for k in range(3):
        d, eps = _plane_dist(T, D, p, T[q, 2 * k], T[q, 2 * k + 1], T[q, _Z + k])
        if abs(d) > eps:
            return False
    return not (_separated(T, p, q) or _separated(T, q, p))


@njit(cache=True)
def _compare(T, D, B, face, p, q):
    """Which of the course's tests shows ``p`` may be painted before ``q`` (1..6; 0: none;
    ``_TIE``: test 4, and the two are a coplanar tie).

    Test 1 passes on touching depth extents too, except for two triangles of one constant
    depth (a plane facing the eye): those go on to the other tests. Tests 4 and 5 passed
    only because one triangle lies in the other's plane (every corner within the
    tolerance) mean a tie wherever the two overlap: ``p`` goes first only if its face came
    later (or is the same face: pieces of one face never overlap), so that the first
    submitted is painted last; otherwise only test 6 can pass. When such a pass (test 4)
    finds the two in one plane both ways and overlapping on screen, it returns ``_TIE``:
    the painter's order is undefined there, and :func:`paint` settles their common samples
    with the depth buffer's own depths (a *tie group*).
    """
    if D[q, 1] < D[p, 0] or (D[q, 1] == D[p, 0] and D[q, 0] < D[p, 1]):
        return 1
    if B[p, 3] < B[q, 2] or B[q, 3] < B[p, 2]:
        return 2
    if B[p, 1] < B[q, 0] or B[q, 1] < B[p, 0]:
        return 3
    later = face[p] >= face[q]
    ok = True
    on = True
    for k in range(3):
        d, eps = _plane_dist(T, D, q, T[p, 2 * k], T[p, 2 * k + 1], T[p, _Z + k])
        if d < -eps:
            ok = False
            break
        on = on and d <= eps
    if ok and not on:
        return 4
    if ok and later:
        return _TIE if _coplanar_overlap(T, D, p, q) else 4
    ok = True
    on = True
    for k in range(3):
        d, eps = _plane_dist(T, D, p, T[q, 2 * k], T[q, 2 * k + 1], T[q, _Z + k])
        if d > eps:
            ok = False
            break
        on = on and d >= -eps
    if ok and (later or not on):
        return 5
    if _separated(T, p, q) or _separated(T, q, p):
        return 6
    return 0


@njit(cache=True)
def _vertex(T, t, k, out):
    """Corner ``k`` of triangle ``t`` as (x, y, z, invw, depth, b0, b1, b2)."""
    out[0] = T[t, 2 * k]
    out[1] = T[t, 2 * k + 1]
    out[2] = T[t, _Z + k]
    out[3] = T[t, _W + k]
    out[4] = T[t, _D + k]
    for c in range(3):
        out[5 + c] = T[t, _B + 3 * k + c]


@njit(cache=True)
def _edge_point(va, vb, t, out):
    """The point at screen parameter ``t`` on a -> b: screen-affine values linear in t,
    depth and barycentrics with the perspective-correct parameter."""
    for c in range(4):
        out[c] = va[c] + t * (vb[c] - va[c])
    tp = t * vb[3] / out[3]
    for c in range(4, 8):
        out[c] = va[c] + tp * (vb[c] - va[c])


@njit(cache=True)
def _write_tri(T, face, n, f, v0, v1, v2):
    vs = (v0, v1, v2)
    for k in range(3):
        v = vs[k]
        T[n, 2 * k] = v[0]
        T[n, 2 * k + 1] = v[1]
        T[n, _Z + k] = v[2]
        T[n, _W + k] = v[3]
        T[n, _D + k] = v[4]
        for c in range(3):
            T[n, _B + 3 * k + c] = v[5 + c]
    face[n] = f


@njit(cache=True)
def _split(T, face, t, s, eps, n):
    """Split triangle ``t`` where the screen-affine function with corner values ``s`` is 0.

    Pieces go to rows ``n``, ``n + 1``, ... (positive side first), keeping the corner order
    (winding). Returns the number of pieces, 0 if ``s`` does not change sign beyond ``eps``.
    """
    sg = np.zeros(3, np.int64)
    npos = 0
    nneg = 0
    for k in range(3):
        if s[k] > eps[k]:
            sg[k] = 1
            npos += 1
        elif s[k] < -eps[k]:
            sg[k] = -1
            nneg += 1
    if npos == 0 or nneg == 0:
        return 0
    pos = np.empty((4, 8))
    neg = np.empty((4, 8))
    va = np.empty(8)
    vb = np.empty(8)
    vn = np.empty(8)
    np_, nn = 0, 0
    for i in range(3):
        j = (i + 1) % 3
        _vertex(T, t, i, va)
        if sg[i] >= 0:
            pos[np_] = va
            np_ += 1
        if sg[i] <= 0:
            neg[nn] = va
            nn += 1
        if sg[i] * sg[j] < 0:
            _vertex(T, t, j, vb)
            _edge_point(va, vb, s[i] / (s[i] - s[j]), vn)
            pos[np_] = vn
            np_ += 1
            neg[nn] = vn
            nn += 1
    m = 0
    f = face[t]
    for k in range(1, np_ - 1):
        _write_tri(T, face, n + m, f, pos[0], pos[k], pos[k + 1])
        m += 1
    for k in range(1, nn - 1):
        _write_tri(T, face, n + m, f, neg[0], neg[k], neg[k + 1])
        m += 1
    return m


@njit(cache=True)
def _plane_values(T, D, plane, t, s, eps):
    for k in range(3):
        s[k], eps[k] = _plane_dist(T, D, plane, T[t, 2 * k], T[t, 2 * k + 1], T[t, _Z + k])


@njit(cache=True)
def _line_values(T, a, e, t, s, eps):
    """Edge ``e`` line of triangle ``a`` evaluated at the corners of ``t``."""
    j = (e + 1) % 3
    ax, ay = T[a, 2 * e], T[a, 2 * e + 1]
    dx, dy = T[a, 2 * j] - ax, T[a, 2 * j + 1] - ay
    tol = _LINE_EPS * (abs(dx) + abs(dy))
    for k in range(3):
        s[k] = dx * (T[t, 2 * k + 1] - ay) - dy * (T[t, 2 * k] - ax)
        eps[k] = tol


@njit(cache=True)
def _split_pair(T, D, face, p, q, n, s, eps):
    """Split one of ``p``, ``q`` where ``p`` may not be painted before ``q`` (a link of a
    cycle): ``q`` by the plane of ``p``, else ``p`` by the plane of ``q`` (the one that
    strictly crosses); when neither plane crosses the other (as in a cycle of three), along
    the line of an edge of the other in the image plane. Pieces go to rows ``n``, ...

    Returns (number of pieces, the triangle split, the cut: ``_CUT_PLANE`` or
    ``_CUT_EDGE``), or (0, -1, -1) if neither can be split.
    """
    _plane_values(T, D, p, q, s, eps)
    m = _split(T, face, q, s, eps, n)
    if m > 0:
        return m, q, _CUT_PLANE
    _plane_values(T, D, q, p, s, eps)
    m = _split(T, face, p, s, eps, n)
    if m > 0:
        return m, p, _CUT_PLANE
    for e in range(3):
        _line_values(T, q, e, p, s, eps)
        m = _split(T, face, p, s, eps, n)
        if m > 0:
            return m, p, _CUT_EDGE
    for e in range(3):
        _line_values(T, p, e, q, s, eps)
        m = _split(T, face, q, s, eps, n)
        if m > 0:
            return m, q, _CUT_EDGE
    return 0, -1, -1


@njit(cache=True)
def _tile_size(B, nR):
    """Tile side (pixels): the power of two in 8..256 nearest above twice the median
    sample-box side of the sorted triangles ``0 .. nR - 1`` (timed on UV spheres of 20k
    and 1M triangles at 1024x1024: smaller tiles list a triangle in more tiles, larger
    ones compare more pairs that do not overlap)."""
    if nR == 0:
        return 8
    # the median by counting: sides above 128 all count as "large" (only the order matters,
    # and any median above 128 gives 256)
    hist = np.zeros(130, np.int64)
    for t in range(nR):
        hist[min(max(B[t, 1] - B[t, 0], B[t, 3] - B[t, 2]) + 1, 129)] += 1
    med = 0
    acc = 0
    while acc + hist[med] <= nR // 2:
        acc += hist[med]
        med += 1
    ts = 8
    while ts < 2 * med and ts < 256:
        ts *= 2
    return ts


@njit(cache=True)
def _tdiv(a, ts, lg):
    """``a // ts`` for ``a >= 0``: a shift when ``ts == 1 << lg`` (``lg`` from
    ``_log2``), else a division."""
    return a >> lg if lg >= 0 else a // ts


@njit(cache=True)
def _log2(ts):
    """``lg`` with ``ts == 1 << lg``, or -1 when ``ts`` is not a power of two."""
    lg = 0
    while (1 << lg) < ts:
        lg += 1
    return lg if (1 << lg) == ts else -1


@njit(cache=True)
def _bin(D, B, nR, ts, width, height):
    """Screen tiles of side ``ts``: which of the sorted triangles ``0 .. nR - 1`` have sample
    boxes that touch each, with what the walk of a tile reads first, stored per entry so
    that the walk reads memory in order.

    Returns
    -------
    ntx : int
        Tiles per row.
    start : (ntiles + 1,) int64
        Tile ``k`` has entries ``start[k]:start[k + 1]``.
    ranks : (e,) int64
        The triangle (its position in the sorted list), increasing within a tile.
    zmax : (e,) float64
        Its greatest depth (``D[:, 1]``).
    box : (e, 4) int64
        Its sample box (``B``: rows i0, i1, columns j0, j1).

    first : (nR,) int64
        The entry of each triangle in the first of its tiles (row-major).

    ``ranks``, ``zmax`` and ``box`` are views of one (e, 6) buffer, an entry's fields side
    by side (one cache line per entry for the walk).
    """
    ntx = (width + ts - 1) // ts
    nty = (height + ts - 1) // ts
    lg = _log2(ts)
    start = np.zeros(ntx * nty + 1, np.int64)
    for t in range(nR):
        for ty in range(_tdiv(B[t, 0], ts, lg), _tdiv(B[t, 1], ts, lg) + 1):
            for tx in range(_tdiv(B[t, 2], ts, lg), _tdiv(B[t, 3], ts, lg) + 1):
                start[ty * ntx + tx + 1] += 1
    for k in range(ntx * nty):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    e = start[-1]
    buf = np.empty((e, 6), np.int64)
    ranks = buf[:, 0]
    zmax = buf.view(np.float64)[:, 1]
    box = buf[:, 2:6]
    first = np.empty(nR, np.int64)
    for t in range(nR):
        first[t] = fill[_tdiv(B[t, 0], ts, lg) * ntx + _tdiv(B[t, 2], ts, lg)]
        for ty in range(_tdiv(B[t, 0], ts, lg), _tdiv(B[t, 1], ts, lg) + 1):
            for tx in range(_tdiv(B[t, 2], ts, lg), _tdiv(B[t, 3], ts, lg) + 1):
                k = ty * ntx + tx
                f = fill[k]
                ranks[f] = t
                zmax[f] = D[t, 1]
                for c in range(4):
                    box[f, c] = B[t, c]
                fill[k] = f + 1
    return ntx, start, ranks, zmax, box, first


@njit(cache=True, parallel=True)
def _clean_scan(G, D, B, face, nR, ts, ntx, tstart, tranks, tzmax, tbox, tfirst):
    """The tile walk of every sorted triangle, in parallel, as ``_paint_order`` would do it
    with that triangle first in the list and nothing moved: whether it may be painted at
    once, and the comparisons counted on the way.

    A triangle at position ``r`` is *clean* when every later triangle sharing a tile with
    it passes one of the tests against it, and none is a coplanar tie. When the walk
    reaches position ``r`` with no moved triangle on the stack and none of the later ones
    gone, its candidates are exactly those: it is painted with these counts (the tests
    read only the rows ``0 .. nR - 1``, which the walk never changes). A triangle compared
    in an earlier tile of the walk is not compared again: its box, and whether the tile's
    depth break comes before it (the tiles are sorted by greatest depth), do not depend on
    the tile, so that tile is the first of their common ones in row-major order.

    Parameters
    ----------
    G, D, B, face
        The records of ``_sorted_rows`` (``G``: raster x, y and NDC z).
    nR : int
        Sorted triangles (rows ``0 .. nR - 1``).
    ts, ntx, tstart, tranks, tzmax, tbox, tfirst
        The tiles (``_bin``).

    Returns
    -------
    clean : (nR,) bool
    cnt : (nR, 7) int32
        Per clean triangle: comparisons, then passes of tests 1..6 (not set for others).
    """
    clean = np.zeros(nR, np.bool_)
    cnt = np.empty((nR, 7), np.int32)
    lg = _log2(ts)
    for p in prange(nR):
        zmin = D[p, 0]
        pflat = D[p, 0] == D[p, 1]
        pi0, pi1, pj0, pj1 = B[p, 0], B[p, 1], B[p, 2], B[p, 3]
        ty0, ty1 = _tdiv(pi0, ts, lg), _tdiv(pi1, ts, lg)
        tx0, tx1 = _tdiv(pj0, ts, lg), _tdiv(pj1, ts, lg)
        ok = True
        ncmp, n1, n2, n3 = 0, 0, 0, 0
        npass = np.zeros(3, np.int64)
        for ty in range(ty0, ty1 + 1):
            if not ok:
                break
            for tx in range(tx0, tx1 + 1):
                tj = ty * ntx + tx
                lo = tstart[tj]
                hi = tstart[tj + 1]
                if ty == ty0 and tx == tx0:
                    lo = tfirst[p]
                    hi = lo
                while lo < hi:
                    mid = (lo + hi) >> 1
                    if tranks[mid] < p:
                        lo = mid + 1
                    else:
                        hi = mid
                k = lo
                end = tstart[tj + 1]
                while k < end:
                    if tzmax[k] < zmin or (tzmax[k] == zmin and not pflat):
                        ncmp += 1
                        n1 += 1
                        break
                    if tbox[k, 3] < pj0 or pj1 < tbox[k, 2]:
                        ncmp += 1
                        n2 += 1
                        k += 1
                        continue
                    if tbox[k, 1] < pi0 or pi1 < tbox[k, 0]:
                        ncmp += 1
                        n3 += 1
                        k += 1
                        continue
                    c = tranks[k]
                    k += 1
                    if c == p:
                        continue
                    if (ty != max(ty0, _tdiv(tbox[k - 1, 0], ts, lg))
                            or tx != max(tx0, _tdiv(tbox[k - 1, 2], ts, lg))):
                        continue
                    ncmp += 1
                    res = _compare(G, D, B, face, p, c)
                    if res == 0 or res == _TIE:
                        ok = False
                        break
                    if res == 1:
                        n1 += 1
                    elif res == 2:
                        n2 += 1
                    elif res == 3:
                        n3 += 1
                    else:
                        npass[res - 4] += 1
                if not ok:
                    break
        if ok:
            clean[p] = True
            cnt[p, 0] = ncmp
            cnt[p, 1], cnt[p, 2], cnt[p, 3] = n1, n2, n3
            cnt[p, 4], cnt[p, 5], cnt[p, 6] = npass[0], npass[1], npass[2]
    return clean, cnt


@njit(cache=True)
def _attributes(T, G, t, nR, src, invw, depth, bary):
    """Fill row ``t`` of the full records ``T`` (what a split reads) if it is a sorted
    row (``t < nR``): raster x, y and NDC z from ``G``, the rest from its input row
    ``src[t]``. Pieces are written to ``T`` in full."""
    if t < nR:
        for c in range(_W):
            T[t, c] = G[t, c]
        u = src[t]
        for k in range(3):
            T[t, _W + k] = invw[u, k]
            T[t, _D + k] = depth[u, k]
            for c in range(3):
                T[t, _B + 3 * k + c] = bary[u, k, c]


@njit(cache=True)
def _event(ev, ne, step, kind, test, p, q, target, first, count):
    """Append one row to the event log ``ev`` (grown by doubling); returns (ev, ne + 1)."""
    if ne >= ev.shape[0]:
        ev2 = np.empty((2 * ev.shape[0] + 64, _NEV), np.int64)
        ev2[:ne] = ev[:ne]
        ev = ev2
    ev[ne, 0], ev[ne, 1], ev[ne, 2], ev[ne, 3] = step, kind, test, p
    ev[ne, 4], ev[ne, 5], ev[ne, 6], ev[ne, 7] = q, target, first, count
    return ev, ne + 1


@njit(cache=True)
def _stable_argsort_desc(a):
    """``np.argsort(-a, kind="mergesort")`` for finite (m,) float64 ``a``, as an LSD radix
    sort (six 11-bit passes over order-preserving integer keys; stable, so equal values
    keep their index order, and ``-0.0`` counts as ``0.0`` as the comparison sort has it).

    Returns (m,) int64.
    """
    m = a.shape[0]
    neg = np.empty(m)
    for i in range(m):
        neg[i] = 0.0 if a[i] == 0.0 else -a[i]
    key = neg.view(np.uint64)
    top = np.uint64(1) << np.uint64(63)
    for i in range(m):
        u = key[i]
        key[i] = ~u if (u & top) else (u | top)
    idx = np.arange(m)
    key2 = np.empty(m, np.uint64)
    idx2 = np.empty(m, np.int64)
    cnt = np.zeros(2049, np.int64)
    mask = np.uint64(2047)
    for sh in range(0, 66, 11):
        shift = np.uint64(sh)
        cnt[:] = 0
        for i in range(m):
            cnt[np.int64((key[i] >> shift) & mask) + 1] += 1
        if cnt.max() == m:
            continue
        for d in range(2048):
            cnt[d + 1] += cnt[d]
        for i in range(m):
            d = np.int64((key[i] >> shift) & mask)
            f = cnt[d]
            key2[f] = key[i]
            idx2[f] = idx[i]
            cnt[d] = f + 1
        key, key2 = key2, key
        idx, idx2 = idx2, idx
    return idx


@njit(cache=True, parallel=True)
def _sorted_rows(xy, z, invw, depth, bary, face0, offsets, width, height):
    """Sort by greatest depth: records (G, face, D, B; see ``_derive``) of the triangles
    that cover a sample, row ``r`` = position ``r`` in the sorted list (surfaces of similar
    depth are near in memory), with 64 spare rows for pieces.

    Equal farthest depths keep the submission order (ties between coincident faces are
    settled by ``_compare``, whatever the order; the sort is ``_stable_argsort_desc``).
    ``G`` (cap, 9): raster x, y and NDC z; ``T`` (cap, 24): the full records, allocated
    and left unfilled (see ``_paint_order``); ``src`` (cap,) int64: the input row
    (submission order) of each record.
    """
    n0 = face0.shape[0]
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    # which cover a sample (``_derive``'s test) and their greatest depth, the sort key
    zmax = np.empty(n0)
    valid = np.zeros(n0, np.bool_)
    for t in prange(n0):
        x0, y0, x1, y1 = xy[t, 0, 0], xy[t, 0, 1], xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        zmax[t] = max(z[t, 0], max(z[t, 1], z[t, 2]))
        i0, i1, j0, j1 = triangle_sample_box(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin,
                                             oymax, width, height)
        valid[t] = i0 <= i1 and j0 <= j1
    R = np.nonzero(valid)[0]
    R = R[_stable_argsort_desc(zmax[R])]
    nR = R.shape[0]
    cap = nR + 64
    T = np.empty((cap, _NC))
    G = np.empty((cap, _W))
    face = np.empty(cap, np.int32)
    src = np.empty(cap, np.int64)
    D = np.empty((cap, 4))
    B = np.empty((cap, 4), np.int64)
    D[nR:] = 0.0
    B[nR:] = 0
    for r in prange(nR):
        t = R[r]
        for k in range(3):
            G[r, 2 * k] = xy[t, k, 0]
            G[r, 2 * k + 1] = xy[t, k, 1]
            G[r, _Z + k] = z[t, k]
        face[r] = face0[t]
        src[r] = t
        _derive(G, D, B, r, oxmin, oxmax, oymin, oymax, width, height)
    return T, G, face, D, B, src


@njit(cache=True)
def _compare_and_tie(G, D, B, face, p, c, ties, tied, counters):
    """Compare ``p`` with ``c`` (:func:`_compare`), count it, and note a coplanar tie.

    A tie (``_TIE``) is entered in ``ties`` and both rows marked in ``tied``; for the
    order it counts as test 4 passed. Returns the test that passed (1..6), 0 for none.
    """
    res = _compare(G, D, B, face, p, c)
    if res == _TIE:
        ties.append((p, c))
        tied[p] = True
        tied[c] = True
        res = 4
    counters[_C_CMP] += 1
    counters[_C_PASS + res - 1] += res > 0
    return res


@njit(cache=True)
def _paint_clean_run(pos, nR, clean, ccnt, order, no, gone, counters, it, max_iter):
    """Paint at once the clean triangles from position ``pos`` on (``_clean_scan``), with
    the counts found there; only while nothing is moved and nothing ahead is gone (the
    sorted rows are then the list itself). Returns (pos, no, it)."""
    while pos < nR and clean[pos] and it < max_iter:
        it += 1
        counters[_C_CMP] += ccnt[pos, 0]
        for c in range(6):
            counters[_C_PASS + c] += ccnt[pos, c + 1]
        order[no] = pos
        no += 1
        gone[pos] = True
        pos += 1
    return pos, no, it


@njit(cache=True)
def _blocker_on_stack(G, D, B, face, p, stack, top, ties, tied, counters):
    """The first moved triangle ``stack[0 .. top - 1]`` that ``p`` may not precede, as a
    stack index; -1 for none."""
    for k in range(top):
        if _compare_and_tie(G, D, B, face, p, stack[k], ties, tied, counters) == 0:
            return k
    return -1


@njit(cache=True)
def _blocker_in_list(G, D, B, face, p, first, nR, gone, ties, tied, counters):
    """The first triangle of the sorted list from position ``first`` on that ``p`` may not
    precede; -1 for none. The walk stops where the list is entirely nearer than ``p``."""
    for c in range(first, nR):
        if gone[c]:
            continue
        if D[c, 1] < D[p, 0] or (D[c, 1] == D[p, 0] and D[p, 0] < D[p, 1]):
            # sorted by greatest depth: the rest are all entirely nearer (test 1)
            counters[_C_CMP] += 1
            counters[_C_PASS] += 1
            return -1
        if _compare_and_tie(G, D, B, face, p, c, ties, tied, counters) == 0:
            return c
    return -1


@njit(cache=True)
def _blocker_in_tiles(G, D, B, face, p, pos, nR, ts, ntx, tstart, tranks, tzmax, tbox, tcur,
                      gone, seen, stamp, ties, tied, counters):
    """:func:`_blocker_in_list` through the screen tiles of ``p``: the earliest of the first
    triangles of each of its tiles (from position ``pos`` on) that ``p`` may not precede.

    ``tcur`` (per tile, the first entry at or after ``pos``) is advanced on the way;
    ``seen[c] == stamp`` marks the triangles already compared for this ``p``.
    """
    best = nR
    zmin = D[p, 0]
    pflat = D[p, 0] == D[p, 1]
    pi0, pi1, pj0, pj1 = B[p, 0], B[p, 1], B[p, 2], B[p, 3]
    for ty in range(B[p, 0] // ts, B[p, 1] // ts + 1):
        for tx in range(B[p, 2] // ts, B[p, 3] // ts + 1):
            tj = ty * ntx + tx
            k = tcur[tj]
            end = tstart[tj + 1]
            while k < end and tranks[k] < pos:
                k += 1
            tcur[tj] = k
            while k < end:
                c = tranks[k]
                if c >= best:
                    break
                if tzmax[k] < zmin or (tzmax[k] == zmin and not pflat):
                    # sorted by greatest depth: the rest of the tile is nearer
                    counters[_C_CMP] += 1
                    counters[_C_PASS] += 1
                    break
                if tbox[k, 3] < pj0 or pj1 < tbox[k, 2]:
                    counters[_C_CMP] += 1
                    counters[_C_PASS + 1] += 1
                    k += 1
                    continue
                if tbox[k, 1] < pi0 or pi1 < tbox[k, 0]:
                    counters[_C_CMP] += 1
                    counters[_C_PASS + 2] += 1
                    k += 1
                    continue
                k += 1
                if c == p or gone[c] or seen[c] == stamp:
                    continue
                seen[c] = stamp
                if _compare_and_tie(G, D, B, face, p, c, ties, tied, counters) == 0:
                    best = c
                    break
    return best if best < nR else -1


@njit(cache=True)
def _take_out(stack, ns, k, gone, t, ahead):
    """Take triangle ``t`` out of the list: from the stack of moved ones at index ``k``, or
    (``k < 0``) from the sorted list, counted in ``ahead``. Returns (ns, ahead)."""
    if k >= 0:
        for j in range(k, ns - 1):
            stack[j] = stack[j + 1]
        return ns - 1, ahead
    gone[t] = True
    return ns, ahead + 1


@njit(cache=True)
def _grown(a, cap2, nc):
    """``a`` (first axis ``cap``) in a new zeroed array of first axis ``cap2``, its rows
    ``:nc`` kept."""
    out = np.zeros((cap2,) + a.shape[1:], a.dtype)
    out[:nc] = a[:nc]
    return out


@njit(cache=True)
def _grow(cap, n, ns, no, T, G, face, src, tied, D, B, moved, gone, stack, order):
    """Room for three more pieces: every per-row array at least doubled (rows
    ``nR .. n0 - 1``, input triangles that cover no sample, are never filled: ``n`` may
    exceed ``cap``)."""
    cap2 = max(2 * cap, n + 3)
    nc = min(n, cap)
    return (cap2, _grown(T, cap2, nc), _grown(G, cap2, nc), _grown(face, cap2, nc),
            _grown(src, cap2, nc), _grown(tied, cap2, nc), _grown(D, cap2, nc),
            _grown(B, cap2, nc), _grown(moved, cap2, nc), _grown(gone, cap2, nc),
            _grown(stack, cap2, ns), _grown(order, cap2, no))


@njit(cache=True)
def _split_cycle(T, G, D, face, p, q, qk, p_in_stack, stack, ns, n, nR, src, invw, depth,
                 bary, s, eps):
    """Break the cycle closed by ``q`` (moved before) blocking ``p`` again: split one of
    the pair (:func:`_split_pair`) into rows ``n, ...``.

    When neither of ``p``, ``q`` can be split (neither plane crosses the other and no edge
    line cuts either: the same corners on screen, such as pieces of two faces cut along
    their intersection line), their order is settled, ``q`` first, and the cycle is broken
    at another link of the chain ``q <- ... <- p`` of moved triangles (``stack[k]`` may not
    be painted before ``stack[k + 1]``).

    Returns
    -------
    m : int
        Pieces made (0: nothing could be split).
    target, cut : int
        The row split and how (``_CUT_*``).
    sp, sq : int
        The pair whose comparison failed.
    tk : int
        Stack index of ``target``; -1 when it is in the sorted list.
    """
    _attributes(T, G, p, nR, src, invw, depth, bary)
    _attributes(T, G, q, nR, src, invw, depth, bary)
    m, target, cut = _split_pair(T, D, face, p, q, n, s, eps)
    sp, sq, tk = p, q, -1
    if m > 0:
        tk = qk if target == q else (ns - 1 if p_in_stack else -1)
    k = qk
    while m == 0 and k < ns - 1:
        sp, sq = stack[k], stack[k + 1]
        _attributes(T, G, sp, nR, src, invw, depth, bary)
        _attributes(T, G, sq, nR, src, invw, depth, bary)
        m, target, cut = _split_pair(T, D, face, sp, sq, n, s, eps)
        if m > 0:
            tk = k if target == stack[k] else k + 1
        k += 1
    return m, target, cut, sp, sq, tk


@njit(cache=True)
def _paint_rest(order, no, stack, ns, pos, nR, gone):
    """The loop guard: paint the moved triangles, then the rest of the list, as they
    stand. Returns no."""
    for k in range(ns - 1, -1, -1):
        order[no] = stack[k]
        no += 1
    for r in range(pos, nR):
        if not gone[r]:
            order[no] = r
            no += 1
    return no


@njit(cache=True)
def _paint_order(xy, z, invw, depth, bary, face0, offsets, width, height, split, counters,
                 record, tile):
    """The painter's order: sort, compare, reorder, split.

    Parameters
    ----------
    xy, z, invw, depth, bary, face0
        The triangles (:class:`~renderlab.raster.triangles.TriangleList` fields, (m, 3, 2),
        (m, 3), (m, 3), (m, 3), (m, 3, 3), (m,) int32).
    offsets : (S, 2) float64
    width, height : int
    split : bool
    counters : (_NCOUNT,) int64
        Out: comparisons, reorders, splits, unresolved, guard, pieces, passes of tests 1..6,
        tile side (0 unbinned), triangles sorted.
    record : bool
        Log every reorder and split (``events``); False logs nothing.
    tile : int
        Side (pixels) of the screen tiles: the surfaces that may not follow the front one
        are looked for only among those sharing a tile with it (any other pair passes test
        2 or 3). 0: chosen from the triangle sizes (``_tile_size``); -1: no tiles, walk the
        whole depth-overlapping part of the sorted list. The order found is the same.

    Returns
    -------
    T : (n, 24) float64
        Full records (``_NC`` columns) of the rows split and of every piece made; the
        other rows are not filled (``_gather`` reads them from the inputs).
    G : (n, 9) float64
        Raster x, y and NDC z (the first columns of a record: all the tests read) of the
        triangles that cover a sample, in sorted order (their number is
        ``counters[_C_SORTED]``), then of every piece made.
    face : (n,) int32
    order : (k,) int64
        Rows of ``T`` to paint, first to last.
    events : (e, _NEV) int64
        With ``record``: step (triangles painted before), kind (``_EV_*``), test, p, q, the
        triangle split (-1 for a reorder), its first piece row, number of pieces;
        else (0, _NEV).
    ties : (t, 2) int64
        Pairs of rows of ``T`` found coplanar and overlapping (``_compare``), and each
        piece of a split row in such a pair with that row, as found (a pair may appear
        more than once); always kept: the paint needs them.
    src : (n,) int64
        Input row (``xy``, ...; submission order) each row of ``T`` comes from (a piece:
        the triangle it was cut from).

    Notes
    -----
    The list is the stack of moved triangles (``stack[ns - 1]`` at the front), then the
    sorted rows from ``pos`` on that are not ``gone``; the sorted row ``r`` is position
    ``r`` of the sorted list.
    """
    n0 = face0.shape[0]
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    # 1. sort by decreasing (greatest) depth
    T, G, face, D, B, src = _sorted_rows(xy, z, invw, depth, bary, face0, offsets, width,
                                         height)
    nR = G.shape[0] - 64
    cap = G.shape[0]
    counters[_C_SORTED] = nR
    tied = np.zeros(cap, np.bool_)
    moved = np.zeros(cap, np.bool_)
    gone = np.zeros(cap, np.bool_)
    stack = np.empty(cap, np.int64)
    order = np.empty(cap, np.int64)
    ev = np.empty((64 if record else 0, _NEV), np.int64)
    ne = 0
    # coplanar pairs (a list: growing an array here, in the loop, slows the whole walk)
    ties = [(np.int64(0), np.int64(0)) for _ in range(0)]
    # screen tiles of the sorted list (pieces of splits live on the stack, never in it)
    binned = tile >= 0
    ts = (tile if tile > 0 else _tile_size(B, nR)) if binned else 1
    counters[_C_TILE] = ts if binned else 0
    ntx, tstart, tranks, tzmax, tbox, tfirst = _bin(D, B, nR if binned else 0, ts, width,
                                                    height)
    tcur = tstart[:-1].copy()
    seen = np.zeros(nR, np.int64)
    # the walk of each triangle done in advance, in parallel (``_clean_scan``): used while
    # no triangle is moved and none of the sorted list ahead is gone (``ahead`` counts them)
    clean, ccnt = _clean_scan(G, D, B, face, nR if binned else 0, ts, ntx, tstart, tranks,
                              tzmax, tbox, tfirst)
    ahead = 0
    stamp = 0
    n = n0
    ns = 0
    no = 0
    pos = 0
    max_splits = 4 * n0 + 64
    # every step paints a row, moves one (at most once between two splits) or splits
    max_rows = n0 + 3 * max_splits
    max_iter = (max_splits + 2) * max_rows + max_splits + 16
    s = np.empty(3)
    eps = np.empty(3)
    it = 0
    while True:
        if binned and ns == 0 and ahead == 0:
            pos, no, it = _paint_clean_run(pos, nR, clean, ccnt, order, no, gone, counters,
                                           it, max_iter)
        it += 1
        # 2. the surface S at the front of the list
        p_in_stack = ns > 0
        if p_in_stack:
            p = stack[ns - 1]
        else:
            while pos < nR and gone[pos]:
                pos += 1
                ahead -= 1
            if pos >= nR:
                break
            p = pos
        if it > max_iter:
            # cannot happen (every step paints, marks or splits, and splits are capped);
            # kept so that the loop provably ends: paint the rest as it stands
            counters[_C_GUARD] = 1
            no = _paint_rest(order, no, stack, ns, pos, nR, gone)
            break
        # 3. the first S' overlapping S in depth for which every test fails
        qk = _blocker_on_stack(G, D, B, face, p, stack, ns - 1 if p_in_stack else ns, ties,
                               tied, counters)
        q = stack[qk] if qk >= 0 else -1
        if q < 0 and binned:
            stamp += 1
            q = _blocker_in_tiles(G, D, B, face, p, pos, nR, ts, ntx, tstart, tranks, tzmax,
                                  tbox, tcur, gone, seen, stamp, ties, tied, counters)
        elif q < 0:
            q = _blocker_in_list(G, D, B, face, p, pos if p_in_stack else pos + 1, nR, gone,
                                 ties, tied, counters)
        if q >= 0 and not moved[q]:
            # 4a. reorder: S' goes to the front of the list
            moved[q] = True
            counters[_C_REORD] += 1
            if record:
                ev, ne = _event(ev, ne, no, _EV_REORDER, 0, p, q, -1, -1, 0)
            ns, ahead = _take_out(stack, ns, qk, gone, q, ahead)
            stack[ns] = q
            ns += 1
            continue
        if q >= 0:
            # 4b. S' was moved before (since the last split): a cycle q <- ... <- p
            m = 0
            if split and counters[_C_SPLIT] < max_splits:
                if n + 3 > cap:
                    (cap, T, G, face, src, tied, D, B, moved, gone, stack,
                     order) = _grow(cap, n, ns, no, T, G, face, src, tied, D, B, moved, gone,
                                    stack, order)
                m, target, cut, sp, sq, tk = _split_cycle(T, G, D, face, p, q, qk, p_in_stack,
                                                          stack, ns, n, nR, src, invw, depth,
                                                          bary, s, eps)
            if m > 0:
                counters[_C_SPLIT] += 1
                for k in range(m):
                    src[n + k] = src[target]
                    if tied[target]:
                        # the pieces take the place of the row in its tie group
                        ties.append((target, n + k))
                        tied[n + k] = True
                if record:
                    ev, ne = _event(ev, ne, no, _EV_SPLIT, cut, sp, sq, target, n, m)
                ns, ahead = _take_out(stack, ns, tk, gone, target, ahead)
                # The moved triangles left in the list were moved to precede one another
                # up to the triangle just split; the pieces go on top of them untested, so
                # those moves no longer form a chain of failed comparisons ending at the
                # top, and moving one of them again would not show a cycle: they count as
                # unmoved again (a real cycle is found again by fresh moves).
                for k in range(ns):
                    moved[stack[k]] = False
                for k in range(m):
                    for c in range(_W):
                        G[n + k, c] = T[n + k, c]
                # far-side pieces on top
                for k in range(m - 1, -1, -1):
                    if _derive(G, D, B, n + k, oxmin, oxmax, oymin, oymax, width, height):
                        stack[ns] = n + k
                        ns += 1
                n += m
                continue
            counters[_C_UNRES] += 1
        # 5. paint S
        order[no] = p
        no += 1
        if p_in_stack:
            ns -= 1
        else:
            gone[p] = True
            pos += 1
    counters[_C_PIECES] = no
    tie_arr = np.empty((len(ties), 2), np.int64)
    for k in range(len(ties)):
        tie_arr[k, 0], tie_arr[k, 1] = ties[k]
    return T[:n], G[:n], face[:n], order[:no], ev[:ne], tie_arr, src[:n]


@njit(cache=True)
def _tie_tables(order, ties, src, xy, z):
    """Tie groups (connected components of the coplanar pairs ``ties``), as :func:`paint`
    reads them.

    Parameters
    ----------
    order : (k,) int64
        Rows painted, in order.
    ties : (t, 2) int64
        Coplanar overlapping pairs of rows.
    src : (n,) int64
        Source triangle (row of ``xy``, ``z``; submission order) of each row.
    xy : (m, 3, 2) float64
    z : (m, 3) float64
        The triangle list's raster corners and NDC z.

    Returns
    -------
    row_group : (n,) int64
        Smallest row of each row's group; -1 for a row in no pair.
    member : (k,) int64
        Per painting position, its index in the tables below; -1 for none. (0,) when there
        are no ties.
    group : (nm,) int64
        The member's group (``row_group``).
    source : (nm,) int64
        The member's source triangle: the depth buffer's tie rule (first submitted wins).
    corners : (nm, 3, 3) float64
        Raster x, y and NDC z of the source triangle's corners.
    """
    n = src.shape[0]
    parent = np.full(n, -1, np.int64)
    for e in range(ties.shape[0]):
        a, b = ties[e, 0], ties[e, 1]
        if parent[a] < 0:
            parent[a] = a
        if parent[b] < 0:
            parent[b] = b
        ra = _find(parent, a)
        rb = _find(parent, b)
        if ra != rb:
            # the smaller root stays: every root is the smallest row of its group
            parent[max(ra, rb)] = min(ra, rb)
    row_group = np.full(n, -1, np.int64)
    for r in range(n):
        if parent[r] >= 0:
            row_group[r] = _find(parent, r)
    k = order.shape[0]
    nm = 0
    for i in range(k):
        nm += row_group[order[i]] >= 0
    member = np.full(k if nm > 0 else 0, -1, np.int64)
    group = np.empty(nm, np.int64)
    source = np.empty(nm, np.int64)
    corners = np.empty((nm, 3, 3))
    m = 0
    for i in range(k):
        r = order[i]
        if row_group[r] >= 0:
            member[i] = m
            group[m] = row_group[r]
            t = src[r]
            source[m] = t
            for c in range(3):
                corners[m, c, 0] = xy[t, c, 0]
                corners[m, c, 1] = xy[t, c, 1]
                corners[m, c, 2] = z[t, c]
            m += 1
    return row_group, member, group, source, corners


@njit(cache=True)
def _paint_tie_member(E, TL, t, at, mt, gt, i0, i1, j0, j1, offsets, ids, member, group,
                      source, SE, STL, sinva, sz):
    """Paint triangle ``t`` (painting position ``at``), tie member ``mt`` of group ``gt``,
    over rows ``i0 .. i1``, columns ``j0 .. j1``: on a sample painted by a member of its
    own group it wins only with the depth buffer's test on their source triangles (the
    nearer NDC z, the first submitted on exact ties). Returns (samples written, samples
    compared)."""
    cnt = 0
    cmp_ = 0
    for i in range(i0, i1 + 1):
        for s in range(offsets.shape[0]):
            py = i + offsets[s, 1]
            for j in range(j0, j1 + 1):
                px = j + offsets[s, 0]
                inside, _, _, _ = covers(E, TL, t, px, py)
                if not inside:
                    continue
                u = ids[i, j, s]
                mu = member[u] if u >= 0 else -1
                if mu >= 0 and group[mu] == gt:
                    cmp_ += 1
                    _, f0, f1, f2 = covers(SE, STL, mt, px, py)
                    zt = depth_at(sz, sinva, mt, f0, f1, f2)
                    _, f0, f1, f2 = covers(SE, STL, mu, px, py)
                    zu = depth_at(sz, sinva, mu, f0, f1, f2)
                    if not nearer(zt, source[mt], zu, source[mu]):
                        continue
                ids[i, j, s] = at
                cnt += 1
    return cnt, cmp_


@njit(cache=True, parallel=True)
def _paint_kernel(xy, E, TL, offsets, band_h, ids, member, group, source, SE, STL, sinva,
                  sz, first):
    """Paint triangles in index order (see :func:`paint`), settling tie groups per sample.

    ``E, TL`` are the raster core's edge table of the triangles ``xy``
    (:func:`renderlab.raster.core.triangle_table`); ``SE, STL, sinva, sz`` the table and
    corner NDC z of the tie members' source triangles (the depth buffer's depth there).

    Returns (samples written, samples where two members of a tie group were compared).
    """
    h, w, S = ids.shape
    m = xy.shape[0]
    nb = (h + band_h - 1) // band_h
    has_ties = member.shape[0] > 0
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    box = np.empty((m, 4), np.int64)
    start = np.zeros(nb + 1, np.int64)
    for t in prange(m):
        i0, i1, j0, j1 = triangle_sample_box(xy[t, 0, 0], xy[t, 0, 1], xy[t, 1, 0],
                                             xy[t, 1, 1], xy[t, 2, 0], xy[t, 2, 1],
                                             oxmin, oxmax, oymin, oymax, w, h)
        if i0 > i1 or j0 > j1:
            i0, i1 = 0, -1
        box[t, 0], box[t, 1], box[t, 2], box[t, 3] = i0, i1, j0, j1
    # bucket the triangles by the bands of rows they reach
    for t in range(m):
        if box[t, 0] <= box[t, 1]:
            for b in range(box[t, 0] // band_h, box[t, 1] // band_h + 1):
                start[b + 1] += 1
    for b in range(nb):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    lst = np.empty(start[-1], np.int64)
    for t in range(m):
        if box[t, 0] <= box[t, 1]:
            for b in range(box[t, 0] // band_h, box[t, 1] // band_h + 1):
                lst[fill[b]] = t
                fill[b] += 1
    written = np.zeros(nb, np.int64)
    settled = np.zeros(nb, np.int64)
    for band in prange(nb):
        r0 = band * band_h
        r1 = min(h, r0 + band_h) - 1
        cnt = 0
        cmp_ = 0
        for k in range(start[band], start[band + 1]):
            t = lst[k]
            at = first + t
            mt = member[at] if has_ties else -1
            gt = group[mt] if mt >= 0 else -1
            i0 = max(box[t, 0], r0)
            i1 = min(box[t, 1], r1)
            j0, j1 = box[t, 2], box[t, 3]
            if mt >= 0:
                c_w, c_cmp = _paint_tie_member(E, TL, t, at, mt, gt, i0, i1, j0, j1, offsets,
                                               ids, member, group, source, SE, STL, sinva, sz)
                cnt += c_w
                cmp_ += c_cmp
                continue
            # the raster core's inside test (:func:`~renderlab.raster.core.covers`, the
            # same arithmetic), its row part hoisted out of the loop over a row's samples
            a0, b0, ox0, oy0, t0 = E[t, 0, 0], E[t, 0, 1], E[t, 0, 2], E[t, 0, 3], TL[t, 0]
            a1, b1, ox1, oy1, t1 = E[t, 1, 0], E[t, 1, 1], E[t, 1, 2], E[t, 1, 3], TL[t, 1]
            a2, b2, ox2, oy2, t2 = E[t, 2, 0], E[t, 2, 1], E[t, 2, 2], E[t, 2, 3], TL[t, 2]
            for i in range(i0, i1 + 1):
                for s in range(S):
                    py = i + offsets[s, 1]
                    dxs = offsets[s, 0]
                    e0r = a0 * (py - oy0)
                    e1r = a1 * (py - oy1)
                    e2r = a2 * (py - oy2)
                    for j in range(j0, j1 + 1):
                        px = j + dxs
                        e0 = e0r - b0 * (px - ox0)
                        e1 = e1r - b1 * (px - ox1)
                        e2 = e2r - b2 * (px - ox2)
                        if (edge_inside(e0, t0) and edge_inside(e1, t1)
                                and edge_inside(e2, t2)):
                            ids[i, j, s] = at
                            cnt += 1
        written[band] = cnt
        settled[band] = cmp_
    return written.sum(), settled.sum()


class _Corners(NamedTuple):
    """Raster corners (m, 3, 2) and NDC z (m, 3) float64: what
    :func:`renderlab.raster.core.table_of` reads of a triangle list."""

    xy: np.ndarray
    z: np.ndarray

    def __len__(self) -> int:
        return len(self.xy)


_NO_MEMBER = np.zeros(0, np.int64)
_NO_TIES = table_of(_Corners(np.zeros((0, 3, 2)), np.zeros((0, 3))))


def paint_ties(xy, offsets, band_h, ids, ties=None, first=0):
    """:func:`paint`, returning (samples written, samples settled by a tie group)."""
    xy = np.ascontiguousarray(xy, np.float64)
    E, TL, _, _, _ = table_of(_Corners(xy, np.zeros(xy.shape[:2])))
    if ties is None or not len(ties["group"]):
        member, group, source = _NO_MEMBER, _NO_MEMBER, _NO_MEMBER
        SE, STL, sinva, _, sz = _NO_TIES
    else:
        member = np.ascontiguousarray(ties["member"], np.int64)
        group = np.ascontiguousarray(ties["group"], np.int64)
        source = np.ascontiguousarray(ties["source"], np.int64)
        corners = np.asarray(ties["corners"], np.float64)
        SE, STL, sinva, _, sz = table_of(_Corners(np.ascontiguousarray(corners[:, :, :2]),
                                                  corners[:, :, 2]))
        if len(member) < first + len(xy):
            raise ValueError("ties: 'member' must cover every painting position")
    w, c = _paint_kernel(xy, E, TL, offsets, int(band_h), ids, member, group, source, SE,
                         STL, sinva, sz, int(first))
    return int(w), int(c)


def paint(xy, offsets, band_h, ids, ties=None, first=0):
    """Paint triangles in index order: each writes its painting position into the samples
    it covers, except where a tie group decides otherwise.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners, in painting order (positions ``first .. first + m - 1``).
    offsets : (S, 2) float64
    band_h : int
    ids : (H, W, S) int32
        In: -1 (or an earlier painting, positions below ``first``, which later triangles
        paint over). Out: position of the last triangle covering each sample.
    ties : dict or None
        The depth sort's ``record["ties"]``: ``member`` (k,) int64 (per painting
        position: its row in the tables, -1 for none), ``group``, ``source`` (nm,) int64,
        ``corners`` (nm, 3, 3) float64 (see ``_tie_tables``). Where a triangle of a tie
        group covers a sample painted by a member of the same group, it takes the sample
        only if its source triangle's depth there, the depth buffer's own float64 NDC z,
        is nearer, or equal and submitted first: the depth buffer's result on coplanar
        overlaps. None: a plain painting (later ones overwrite earlier ones).
    first : int
        Painting position of ``xy[0]``.

    Returns
    -------
    int
        Samples written (counted once per triangle).

    Notes
    -----
    Each band of ``band_h`` rows paints, in index order, only the triangles whose sample
    rows reach it (bucketed first), so a band does not look at every triangle.
    """
    return paint_ties(xy, offsets, band_h, ids, ties, first)[0]


@njit(cache=True, parallel=True)
def _gather(T, G, face, order, nR, src, invw0, depth0, bary0):
    """The painted rows ``order`` as TriangleList fields (xy, z, invw, depth, bary, face),
    contiguous: xy and z from ``G``, invw, depth and bary of a sorted row (below ``nR``)
    from its input row ``src`` of ``invw0``, ``depth0``, ``bary0`` (the triangle list's),
    of a piece from ``T`` (see ``_paint_order``)."""
    k = order.shape[0]
    xy = np.empty((k, 3, 2))
    z = np.empty((k, 3))
    invw = np.empty((k, 3))
    depth = np.empty((k, 3))
    bary = np.empty((k, 3, 3))
    f = np.empty(k, np.int32)
    for i in prange(k):
        t = order[i]
        f[i] = face[t]
        for c in range(3):
            xy[i, c, 0] = G[t, 2 * c]
            xy[i, c, 1] = G[t, 2 * c + 1]
            z[i, c] = G[t, _Z + c]
        if t < nR:
            u = src[t]
            for c in range(3):
                invw[i, c] = invw0[u, c]
                depth[i, c] = depth0[u, c]
                for e in range(3):
                    bary[i, c, e] = bary0[u, c, e]
        else:
            for c in range(3):
                invw[i, c] = T[t, _W + c]
                depth[i, c] = T[t, _D + c]
                for e in range(3):
                    bary[i, c, e] = T[t, _B + 3 * c + e]
    return xy, z, invw, depth, bary, f


def _records(tris: TriangleList) -> np.ndarray:
    """(m, 24) float64 triangle records from a TriangleList."""
    m = len(tris)
    T = np.empty((m, _NC))
    T[:, 0:6] = tris.xy.reshape(m, 6)
    T[:, _Z:_Z + 3] = tris.z
    T[:, _W:_W + 3] = tris.invw
    T[:, _D:_D + 3] = tris.depth
    T[:, _B:_NC] = tris.bary.reshape(m, 9)
    return T


def run(geometry, camera, front_mask, samples, split, record, tile=0, pattern="grid"):
    """:func:`renderlab.visibility.depth_sort.depth_sort`'s kernel path.

    ``tile`` is the tile side of ``_paint_order``: 0 chooses it from the triangle sizes;
    ``tile=-1`` compares the front surface with every surface that overlaps it in depth
    instead of only those sharing a screen tile (the same order, more comparisons).
    """
    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    counters = np.zeros(_NCOUNT, np.int64)
    T, G, face, order, ev, tie_pairs, src = _paint_order(
        tris.xy, tris.z, tris.invw, tris.depth, tris.bary, tris.face, tris.offsets,
        tris.width, tris.height, bool(split), counters, record is not None, int(tile))
    k = len(order)
    tie_pairs, row_group, ties = _tie_groups(order, tie_pairs, src, tris)
    pxy, pz, pinvw, pdepth, pbary, pface = _gather(T, G, face, order, counters[_C_SORTED],
                                                   src, tris.invw, tris.depth, tris.bary)
    pieces = TriangleList(face=pface, xy=pxy, z=pz, invw=pinvw, depth=pdepth, bary=pbary,
                          width=tris.width, height=tris.height, offsets=tris.offsets,
                          stats=tris.stats)
    ids = np.full((tris.height, tris.width, len(tris.offsets)), -1, np.int32)
    written, settled = (paint_ties(pieces.xy, tris.offsets, _BAND_H, ids, ties)
                        if k and ids.size else (0, 0))
    c = [int(v) for v in counters]
    stats = {"method": "depth_sort", "split": bool(split), "comparisons": c[_C_CMP],
             "reorders": c[_C_REORD], "splits": c[_C_SPLIT], "unresolved": c[_C_UNRES],
             "pieces": c[_C_PIECES], "guard_hit": bool(c[_C_GUARD]),
             "passed_depth": c[_C_PASS], "passed_x": c[_C_PASS + 1],
             "passed_y": c[_C_PASS + 2], "passed_behind": c[_C_PASS + 3],
             "passed_front": c[_C_PASS + 4], "passed_projection": c[_C_PASS + 5],
             "samples_written": written, "tile": c[_C_TILE],
             "coplanar_pairs": len(tie_pairs),
             "tie_groups": 0 if ties is None else len(np.unique(ties["group"])),
             "tie_samples": settled}
    if record is not None:
        _fill_record(record, G, face, order, ev, c[_C_SORTED], tris.offsets, tie_pairs,
                     row_group, ties)
    return fragments_from_ids(pieces, ids, stats)


def _tie_groups(order, tie_pairs, src, tris):
    """(the tie pairs, each once, sorted; ``row_group``; the ``ties`` argument of
    :func:`paint`) from the pairs found, or (pairs, None, None) without any."""
    if not len(tie_pairs):
        return tie_pairs, None, None
    row_group, member, group, source, corners = _tie_tables(order, tie_pairs, src, tris.xy,
                                                            tris.z)
    ties = {"member": member, "group": group, "source": source, "corners": corners}
    return np.unique(np.sort(tie_pairs, axis=1), axis=0), row_group, ties


def fill_record(record, rows, src, order, events, n_sorted, tie_pairs, tris):
    """Fill ``record`` (see :func:`renderlab.visibility.depth_sort.depth_sort`) from a walk
    made elsewhere (the reference's): its rows (a TriangleList: the sorted triangles, then
    every piece), their source rows in ``tris``, the rows painted, the events as
    ``_NEV``-tuples and the tie pairs of rows."""
    order = np.asarray(order, np.int64)
    tie_pairs = np.asarray(tie_pairs, np.int64).reshape(-1, 2)
    tie_pairs, row_group, ties = _tie_groups(order, tie_pairs, np.asarray(src, np.int64), tris)
    G = np.concatenate([rows.xy.reshape(-1, 6), rows.z], axis=1)
    _fill_record(record, G, rows.face, order, np.asarray(events, np.int64).reshape(-1, _NEV),
                 n_sorted, tris.offsets, tie_pairs, row_group, ties)


def _fill_record(record, G, face, order, ev, n0, offsets, tie_pairs, row_group, ties):
    n = len(G)
    record["pieces"] = np.ascontiguousarray(G[:, 0:6].reshape(n, 3, 2))
    record["order"] = np.asarray(order, np.int64)
    record["piece_face"] = np.asarray(face, np.int32)
    record["piece_split"] = np.arange(n) >= n0
    record["offsets"] = offsets
    record["band_h"] = _BAND_H
    events = []
    for step, kind, test, p, q, target, first, count in ev.tolist():
        e = {"step": step, "kind": "reorder" if kind == _EV_REORDER else "split",
             "test": "none" if kind == _EV_REORDER else "cycle", "p": p, "q": q}
        if kind == _EV_SPLIT:
            e.update(cut="plane" if test == _CUT_PLANE else "edge", target=target,
                     new=list(range(first, first + count)))
        events.append(e)
    record["events"] = events
    record["tie_pairs"] = np.asarray(tie_pairs, np.int64).reshape(-1, 2)
    record["tie_group"] = (np.full(n, -1, np.int64) if row_group is None
                           else np.asarray(row_group, np.int64))
    record["ties"] = ties


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
