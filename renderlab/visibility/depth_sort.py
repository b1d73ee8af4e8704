"""The depth-sorting method, the painter's algorithm (course section 5.1.5).

The course: sort the surfaces by decreasing depth, then scan-convert them in that order,
farthest first, each covering what was painted before; a surface ``S`` whose depth extent
overlaps another ``S'`` needs further comparisons before it may be painted, and surfaces that
intersect (or overlap cyclically) defeat a plain sort.

What renderlab does (Newell, Newell and Sancha's version of it):

1. Work on the culled and clipped screen-space triangles
   (:func:`renderlab.raster.triangles.triangle_list`): raster x, y and NDC z. NDC z is affine
   in screen space, so every triangle is a plane ``z = z0 + gx (x - x0) + gy (y - y0)`` and
   the viewer looks along +z from ``z = -inf``: "behind a plane" means a larger z than the
   plane at the same (x, y).
2. Sort by greatest depth: the triangle whose *farthest* corner is farthest comes first.
3. Take the first triangle ``S`` of the list and compare it with every other ``S'`` whose
   depth extent overlaps its own (the sorted list is walked only as far as that overlap
   goes). ``S`` may be painted before ``S'`` when one of these holds, cheapest first:

   1. the depth extents do not overlap (``S'`` entirely nearer);
   2. the x extents do not overlap; 3. the y extents do not overlap (both as the pixel
      columns / rows whose samples the triangles may cover, so "no overlap" is exact);
   4. ``S`` is entirely behind the plane of ``S'``;
   5. ``S'`` is entirely in front of the plane of ``S``;
   6. the projections do not overlap (separating axis among the six edge normals; touching
      counts as separate: with the top-left rule no sample is covered by two triangles
      across a shared edge).

   When test 4 or 5 holds only because ``S`` and ``S'`` lie in one plane, the two tie
   wherever they overlap: the test then counts only if ``S`` comes from a later submitted
   face (or the same one), so that of coincident faces the first submitted is painted last
   and wins, the depth buffer's tie rule.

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
   with the depth buffer's own coverage rule (canonical edges, top-left ties, the helpers of
   :mod:`renderlab.raster.rasterize`), later ones overwriting earlier ones; then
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
only swaps surfaces whose depths at a sample agree to ~1e-10, a tie in practice. Test 6
accepts a corner within ``split_line`` (pixels) of the separating line, the tolerance below
which an edge-line split cuts nothing off: the corners pieces of different splits share are
computed separately and may differ by round-off, and such touching pieces would otherwise
overlap by ~1e-14 pixel, a cycle that no split can break.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import edge_setup
from renderlab.raster.setup import canonical_area2, sample_bbox
from renderlab.raster.triangles import TriangleList, fragments_from_ids, triangle_list
from renderlab.registry import Method, MethodOptions
from renderlab.tolerances import TOL

__all__ = ["depth_sort"]

#: Record layout of one triangle (float64 row): x0 y0 x1 y1 x2 y2 | z0 z1 z2 | invw0..2 |
#: depth0..2 | bary (corner-major, 3 x 3).
_Z, _W, _D, _B, _NC = 6, 9, 12, 15, 24
#: Plane-side tolerance (``TOL.plane_side``) and image-plane line tolerance of the
#: cycle-breaking split (``TOL.split_line``, pixels); aliases: kernels read globals only.
_PLANE_EPS = TOL.plane_side
_LINE_EPS = TOL.split_line
#: Counter slots filled by the sorting kernel.
_C_CMP, _C_REORD, _C_SPLIT, _C_UNRES, _C_GUARD, _C_PIECES, _C_PASS = 0, 1, 2, 3, 4, 5, 6
_NCOUNT = 12
#: Rows per band of the parallel paint.
_BAND_H = 8


@njit(cache=True)
def _derive(T, D, B, t, oxmin, oxmax, oymin, oymax, width, height):
    """Depth extent, plane gradient and sample box of triangle ``t``; False if it covers
    no sample (zero canonical area, as the rasterizer skips, or nothing on screen)."""
    x0, y0, x1, y1, x2, y2 = T[t, 0], T[t, 1], T[t, 2], T[t, 3], T[t, 4], T[t, 5]
    z0, z1, z2 = T[t, _Z], T[t, _Z + 1], T[t, _Z + 2]
    area = canonical_area2(x0, y0, x1, y1, x2, y2)
    D[t, 0] = min(z0, min(z1, z2))
    D[t, 1] = max(z0, max(z1, z2))
    if area == 0.0:
        return False
    D[t, 2] = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / area
    D[t, 3] = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / area
    i0, i1, j0, j1 = sample_bbox(min(x0, min(x1, x2)), max(x0, max(x1, x2)),
                                 min(y0, min(y1, y2)), max(y0, max(y1, y2)),
                                 oxmin, oxmax, oymin, oymax, width, height)
    B[t, 0], B[t, 1], B[t, 2], B[t, 3] = i0, i1, j0, j1
    return i0 <= i1 and j0 <= j1


@njit(cache=True, inline="always")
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
def _compare(T, D, B, face, p, q):
    """Which of the course's tests shows ``p`` may be painted before ``q`` (1..6); 0: none.

    Tests 4 and 5 passed only because one triangle lies in the other's plane (every corner
    within the tolerance) mean a tie wherever the two overlap: the depth buffer keeps the
    first submitted face there, so ``p`` goes first only if its face came later (or is the
    same face: pieces of one face never overlap); otherwise only test 6 can pass.
    """
    if D[q, 1] <= D[p, 0]:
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
    if ok and (later or not on):
        return 4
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

    Returns (number of pieces, the triangle split), or (0, -1) if neither can be split.
    """
    _plane_values(T, D, p, q, s, eps)
    m = _split(T, face, q, s, eps, n)
    if m > 0:
        return m, q
    _plane_values(T, D, q, p, s, eps)
    m = _split(T, face, p, s, eps, n)
    if m > 0:
        return m, p
    for e in range(3):
        _line_values(T, q, e, p, s, eps)
        m = _split(T, face, p, s, eps, n)
        if m > 0:
            return m, p
    for e in range(3):
        _line_values(T, p, e, q, s, eps)
        m = _split(T, face, q, s, eps, n)
        if m > 0:
            return m, q
    return 0, -1


@njit(cache=True)
def _paint_order(T0, face0, offsets, width, height, split, counters):
    """The painter's order: sort, compare, reorder, split.

    Parameters
    ----------
    T0 : (m, 24) float64
        Triangle records (see ``_Z`` ...).
    face0 : (m,) int32
    offsets : (S, 2) float64
    width, height : int
    split : bool
    counters : (_NCOUNT,) int64
        Out: comparisons, reorders, splits, unresolved, guard, pieces, passes of tests 1..6.

    Returns
    -------
    T : (n, 24) float64
        Records of the original triangles and every piece made.
    face : (n,) int32
    order : (k,) int64
        Rows of ``T`` to paint, first to last.
    """
    n0 = T0.shape[0]
    cap = 2 * n0 + 16
    T = np.empty((cap, _NC))
    T[:n0] = T0
    face = np.empty(cap, np.int32)
    face[:n0] = face0
    D = np.zeros((cap, 4))
    B = np.zeros((cap, 4), np.int64)
    moved = np.zeros(cap, np.bool_)
    gone = np.zeros(cap, np.bool_)
    stack = np.empty(cap, np.int64)
    order = np.empty(cap, np.int64)
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    valid = np.zeros(n0, np.bool_)
    for t in range(n0):
        valid[t] = _derive(T, D, B, t, oxmin, oxmax, oymin, oymax, width, height)
    # (equal farthest depths keep the submission order: ties between coincident faces are
    # settled by _compare, whatever the order)
    R = np.nonzero(valid)[0]
    R = R[np.argsort(-D[R, 1], kind="mergesort")]
    nR = R.shape[0]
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
        it += 1
        if ns > 0:
            p = stack[ns - 1]
            p_in_stack = True
        else:
            while pos < nR and gone[R[pos]]:
                pos += 1
            if pos >= nR:
                break
            p = R[pos]
            p_in_stack = False
        if it > max_iter:
            # cannot happen (every step paints, marks or splits, and splits are capped);
            # kept so that the loop provably ends: paint the rest as it stands
            counters[_C_GUARD] = 1
            for k in range(ns - 1, -1, -1):
                order[no] = stack[k]
                no += 1
            for r in range(pos, nR):
                if not gone[R[r]]:
                    order[no] = R[r]
                    no += 1
            break
        q = -1
        qk = -1
        top = ns - 1 if p_in_stack else ns
        for k in range(top):
            c = stack[k]
            res = _compare(T, D, B, face, p, c)
            counters[_C_CMP] += 1
            counters[_C_PASS + res - 1] += res > 0
            if res == 0:
                q = c
                qk = k
                break
        if q < 0:
            for r in range(pos if p_in_stack else pos + 1, nR):
                c = R[r]
                if gone[c]:
                    continue
                counters[_C_CMP] += 1
                if D[c, 1] <= D[p, 0]:
                    # sorted by greatest depth: the rest are all entirely nearer (test 1)
                    counters[_C_PASS] += 1
                    break
                res = _compare(T, D, B, face, p, c)
                counters[_C_PASS + res - 1] += res > 0
                if res == 0:
                    q = c
                    break
        paint = q < 0
        if not paint and not moved[q]:
            # reorder: q goes to the front of the list
            moved[q] = True
            counters[_C_REORD] += 1
            if qk >= 0:
                for k in range(qk, ns - 1):
                    stack[k] = stack[k + 1]
                ns -= 1
            else:
                gone[q] = True
            stack[ns] = q
            ns += 1
            continue
        if not paint:
            # q was moved before (since the last split): a cycle q <- ... <- p
            m = 0
            target = -1
            tk = -1
            if split and counters[_C_SPLIT] < max_splits:
                if n + 3 > cap:
                    cap2 = 2 * cap
                    T2 = np.empty((cap2, _NC))
                    T2[:n] = T[:n]
                    T = T2
                    f2 = np.empty(cap2, np.int32)
                    f2[:n] = face[:n]
                    face = f2
                    D2 = np.zeros((cap2, 4))
                    D2[:n] = D[:n]
                    D = D2
                    B2 = np.zeros((cap2, 4), np.int64)
                    B2[:n] = B[:n]
                    B = B2
                    m2 = np.zeros(cap2, np.bool_)
                    m2[:n] = moved[:n]
                    moved = m2
                    g2 = np.zeros(cap2, np.bool_)
                    g2[:n] = gone[:n]
                    gone = g2
                    s2 = np.empty(cap2, np.int64)
                    s2[:ns] = stack[:ns]
                    stack = s2
                    o2 = np.empty(cap2, np.int64)
                    o2[:no] = order[:no]
                    order = o2
                    cap = cap2
                m, target = _split_pair(T, D, face, p, q, n, s, eps)
                if m > 0:
                    tk = qk if target == q else (ns - 1 if p_in_stack else -1)
                # Neither of p, q can be split (neither plane crosses the other and no edge
                # line cuts either: the same corners on screen, such as pieces of two faces
                # cut along their intersection line): their order is settled, q first, and
                # the cycle is broken at another link of the chain q <- ... <- p of moved
                # triangles (stack[k] may not be painted before stack[k + 1]).
                k = qk
                while m == 0 and k < ns - 1:
                    m, target = _split_pair(T, D, face, stack[k], stack[k + 1], n, s, eps)
                    if m > 0:
                        tk = k if target == stack[k] else k + 1
                    k += 1
            if m == 0:
                counters[_C_UNRES] += 1
                paint = True
            else:
                counters[_C_SPLIT] += 1
                if tk >= 0:
                    for k in range(tk, ns - 1):
                        stack[k] = stack[k + 1]
                    ns -= 1
                else:
                    gone[target] = True
                # The moved triangles left in the list were moved to precede one another
                # up to the triangle just split; the pieces go on top of them untested, so
                # those moves no longer form a chain of failed comparisons ending at the
                # top, and moving one of them again would not show a cycle: they count as
                # unmoved again (a real cycle is found again by fresh moves).
                for k in range(ns):
                    moved[stack[k]] = False
                # far-side pieces on top
                for k in range(m - 1, -1, -1):
                    if _derive(T, D, B, n + k, oxmin, oxmax, oymin, oymax, width, height):
                        stack[ns] = n + k
                        ns += 1
                n += m
                continue
        if paint:
            order[no] = p
            no += 1
            if p_in_stack:
                ns -= 1
            else:
                gone[p] = True
                pos += 1
    counters[_C_PIECES] = no
    return T[:n], face[:n], order[:no]


@njit(cache=True, parallel=True)
def _paint(xy, offsets, band_h, ids):
    """Paint triangles in index order: each writes its index into the samples it covers.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners, in painting order.
    offsets : (S, 2) float64
    band_h : int
    ids : (H, W, S) int32
        In: -1. Out: index of the last triangle covering each sample.

    Returns
    -------
    int
        Samples written (covered, counted once per triangle).
    """
    h, w, S = ids.shape
    m = xy.shape[0]
    nb = (h + band_h - 1) // band_h
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    written = np.zeros(nb, np.int64)
    for band in prange(nb):
        r0 = band * band_h
        r1 = min(h, r0 + band_h) - 1
        cnt = 0
        for t in range(m):
            x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
            x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
            x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
            i0, i1, j0, j1 = sample_bbox(
                min(x0, min(x1, x2)), max(x0, max(x1, x2)),
                min(y0, min(y1, y2)), max(y0, max(y1, y2)),
                oxmin, oxmax, oymin, oymax, w, h)
            i0 = max(i0, r0)
            i1 = min(i1, r1)
            if i0 > i1 or j0 > j1:
                continue
            area = canonical_area2(x0, y0, x1, y1, x2, y2)
            if area == 0.0:
                continue
            sign = 1.0 if area > 0.0 else -1.0
            a0, b0, ox0, oy0, t0 = edge_setup(x1, y1, x2, y2, sign)
            a1, b1, ox1, oy1, t1 = edge_setup(x2, y2, x0, y0, sign)
            a2, b2, ox2, oy2, t2 = edge_setup(x0, y0, x1, y1, sign)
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
                        if (((e0 > 0.0) or ((e0 == 0.0) and t0))
                                and ((e1 > 0.0) or ((e1 == 0.0) and t1))
                                and ((e2 > 0.0) or ((e2 == 0.0) and t2))):
                            ids[i, j, s] = t
                            cnt += 1
        written[band] = cnt
    return written.sum()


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


def depth_sort(geometry, camera, front_mask=None, samples: int = 1,
               split: bool = True) -> FragmentBuffer:
    """Render visibility with the depth-sorting (painter's) method.

    Parameters
    ----------
    geometry : Geometry
        World-space mesh: ``vertices`` (nv, 3), ``faces`` (nf, 3).
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces to keep (back-face culling done by the caller); None keeps every face.
    samples : int
        Samples per pixel (``raster.samples.SUPPORTED_SAMPLES``).
    split : bool
        Split triangles to break cycles (cyclic overlap, interpenetration). False: reorder
        only, and paint a detected cycle as it stands (the naive method's failure).

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2), with ``stats``: the
        setup counters plus ``method``, ``comparisons`` (pairs compared), ``reorders``,
        ``splits``, ``unresolved`` (cycles painted unsplit), ``pieces`` (triangles painted),
        ``passed_depth`` / ``passed_x`` / ``passed_y`` / ``passed_behind`` /
        ``passed_front`` / ``passed_projection`` (which test settled each comparison),
        ``samples_written``, ``guard_hit``.
    """
    tris = triangle_list(geometry, camera, front_mask, samples)
    counters = np.zeros(_NCOUNT, np.int64)
    T, face, order = _paint_order(_records(tris), tris.face, tris.offsets, tris.width,
                                  tris.height, bool(split), counters)
    P = T[order]
    k = len(order)
    pieces = TriangleList(face=np.ascontiguousarray(face[order]),
                          xy=np.ascontiguousarray(P[:, 0:6].reshape(k, 3, 2)),
                          z=np.ascontiguousarray(P[:, _Z:_Z + 3]),
                          invw=np.ascontiguousarray(P[:, _W:_W + 3]),
                          depth=np.ascontiguousarray(P[:, _D:_D + 3]),
                          bary=np.ascontiguousarray(P[:, _B:_NC].reshape(k, 3, 3)),
                          width=tris.width, height=tris.height, offsets=tris.offsets,
                          stats=tris.stats)
    ids = np.full((tris.height, tris.width, len(tris.offsets)), -1, np.int32)
    written = int(_paint(pieces.xy, tris.offsets, _BAND_H, ids)) if k and ids.size else 0
    c = [int(v) for v in counters]
    stats = {"method": "depth_sort", "split": bool(split), "comparisons": c[_C_CMP],
             "reorders": c[_C_REORD], "splits": c[_C_SPLIT], "unresolved": c[_C_UNRES],
             "pieces": c[_C_PIECES], "guard_hit": bool(c[_C_GUARD]),
             "passed_depth": c[_C_PASS], "passed_x": c[_C_PASS + 1],
             "passed_y": c[_C_PASS + 2], "passed_behind": c[_C_PASS + 3],
             "passed_front": c[_C_PASS + 4], "passed_projection": c[_C_PASS + 5],
             "samples_written": written}
    return fragments_from_ids(pieces, ids, stats)


class DepthSortOptions(MethodOptions):
    """``render.depth_sort``."""

    #: Split triangles to break cycles; false keeps the naive painter's failures.
    split: bool = True


def _note(options) -> str:
    return "depth_sort: " + ("overlap tests, reordering and splitting" if options.split
                             else "split: false (the naive painter's: cycles stay wrong)")


METHOD = Method("depth_sort", "visibility", depth_sort,
                "depth sort (the painter's, Newell-Newell-Sancha): paint far to near, "
                "reorder and split (section 5.1.5)",
                options=DepthSortOptions, note=_note)


def _refresh_caches():
    from renderlab._jit import refresh_module_caches
    from renderlab import tolerances
    from renderlab.raster import rasterize, setup

    refresh_module_caches(globals(), (rasterize.__file__, setup.__file__, tolerances.__file__))


_refresh_caches()
