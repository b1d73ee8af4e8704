"""The scan-line method (course section 5.1.4, "4. Scan Line Method"), an image-space method.

The course's algorithm, with each screen-space triangle of
:func:`renderlab.raster.triangles.triangle_list` as one polygon ("surface"):

Edge table
    Every edge of every triangle: an end point ``(xa, ya)``, the inverse slope ``dx/dy``
    and a pointer to its polygon (the edge's row of the polygon's ``edge_*`` arrays). The
    polygons are bucketed by their first scan line (sorted by it), so each scan line adds
    the polygons (with their edges) that start on it.
Polygon table
    The plane coefficients ``A, B, C, D`` of ``z = -(A x + B y + D) / C`` in raster x, y
    with NDC z (screen-affine, smaller is nearer), the face id (which gives the material),
    and the exact edge-function coefficients of its three edges (for coverage, below).
Active edge list
    For each scan line (one per distinct sample row ``y = i + dy``: with ``samples > 1``
    every distinct ``dy`` of :func:`renderlab.raster.samples.sample_offsets` is its own scan
    line), the edges of the polygons crossing it, with their x updated incrementally from
    the previous scan line (``x += dx/dy * step``). The left crossings and the right
    crossings are kept in two lists sorted by x; the order persists from one scan line to
    the next and is repaired by insertion sort (coherence: almost no work when nothing
    swaps).
Spans and flags
    Walking the two sorted lists together from left to right, each crossing turns its
    polygon's in/out flag on (left) or off (right). Between two consecutive crossings the
    set of flags is constant: where exactly one flag is on the surface is known and no
    depth is computed; where several are on, each candidate's depth is computed
    incrementally along the span (``z' = z - A/C`` per pixel, ``-B/C`` per scan line) and
    the nearest wins. Gaps with no flag on are background.

Exactness (what renderlab adds to the course)
---------------------------------------------
*Coverage.* A crossing's x only seeds the search: the sample column where a polygon's
span starts (ends) is decided with the depth buffer's own edge-function inside test
(:func:`renderlab.raster.rasterize.edge_setup`, the canonical-edge top-left rule, the
same float64 expressions). Along a sample row each edge's test is monotone in the column
(``E = er - b (px - ox)`` is a monotone function of ``px`` in IEEE arithmetic, ``px`` a
monotone function of the column), so for every edge the first column where its test
flips is found exactly by stepping from the seed, and a polygon's covered columns are the
intersection of its three edges' half-lines, clipped to the depth buffer's
:func:`renderlab.raster.setup.sample_bbox`. Hence every polygon covers exactly the samples
the depth buffer covers (``samples_covered`` equals the depth buffer's).

*Depth.* The incremental depths drift (about one ulp per step) and differ in rounding
from the depth buffer's NDC z, which is evaluated directly from the edge functions. Each
polygon carries a bound ``guard`` on that difference (rounding of the incremental walk
over the whole image plus the rounding of the depth buffer's expression, times 8). When
the nearest candidate is nearer than every other by more than the sum of their guards,
it is the depth buffer's winner too. Otherwise (near an intersection line, or coplanar
faces) the close candidates are re-evaluated exactly with the depth buffer's expression
and the smallest wins, ties to the earlier triangle in submission order: the depth
buffer's "first drawn wins" (its test is strict ``<``). So the result equals the depth
buffer's ``prim`` on every sample, even for exact ties (coincident coplanar faces), as
long as the guard holds; ``depth_rechecks`` counts those exact evaluations.

Counters (``FragmentBuffer.stats``)
-----------------------------------
``depth_evaluations``: incremental depth evaluations in overlap spans (one per candidate
per sample). ``depth_evaluations_saved``: what a depth buffer would do (one per covered
sample per covering surface, ``samples_covered``) minus ``depth_evaluations``.
``depth_rechecks``: exact re-evaluations near ties. ``spans``: span segments with at
least one flag on. ``single_surface_samples`` / ``overlap_samples``: samples in spans
with one / several flags on. ``scan_lines``, ``ael_max`` (largest active list).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import edge_setup
from renderlab.raster.setup import canonical_area2, sample_bbox
from renderlab.raster.triangles import TriangleList, fragments_from_ids, triangle_list
from renderlab.registry import Method
from renderlab.tolerances import TOL

__all__ = ["scanline", "polygon_table", "scan_convert"]

#: Columns of the polygon table's float block ``P`` (m, _NP).
_A0, _B0, _OX0, _OY0 = 0, 1, 2, 3      # edge 0 (v1 -> v2), then 1 (v2 -> v0), 2 (v0 -> v1)
_Z0 = 12                                # z0, z1, z2
_INVA = 15
_ZX, _ZY, _ZR0 = 16, 17, 18             # -A/C, -B/C, z at (x=0, y=0)
_GUARD = 19
_NP = 20
_EPS = np.finfo(np.float64).eps
#: Safety factor on the rounding bounds of the depth comparison (``TOL.depth_guard_factor``).
_GUARD_FACTOR = TOL.depth_guard_factor


@njit(cache=True)
def polygon_table(xy, z, offsets, width, height):
    """Build the polygon table and the edge table from screen-space triangles.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners.
    z : (m, 3) float64
        NDC z of the corners.
    offsets : (S, 2) float64
        Sample offsets.
    width, height : int

    Returns
    -------
    P : (m, 20) float64
        Per polygon: edge coefficients ``a, b, ox, oy`` of its three edges (the depth
        buffer's :func:`edge_setup`), ``z0, z1, z2``, ``1 / area``, the plane's depth
        gradients ``-A/C`` and ``-B/C``, its depth at raster (0, 0), and ``guard`` (bound on
        |incremental depth - depth buffer's depth|).
    topleft : (m, 3) bool
        Top-left flag of each edge.
    plane : (m, 4) float64
        ``A, B, C, D`` of ``A x + B y + C z + D = 0`` (raster x, y; NDC z).
    edge_x : (m, 3, 3) float64
        Edge table: for each edge an end point ``xa, ya`` and ``dx/dy`` (inf for a
        horizontal edge).
    box : (m, 4) int64
        Sample bounding box ``i0, i1, j0, j1`` (the depth buffer's ``sample_bbox``); empty
        (``i0 > i1``) for degenerate triangles.
    """
    m = xy.shape[0]
    P = np.zeros((m, _NP))
    topleft = np.zeros((m, 3), np.bool_)
    plane = np.zeros((m, 4))
    edge_x = np.zeros((m, 3, 3))
    box = np.zeros((m, 4), np.int64)
    oxmin = offsets[:, 0].min()
    oxmax = offsets[:, 0].max()
    oymin = offsets[:, 1].min()
    oymax = offsets[:, 1].max()
    for t in range(m):
        x0, y0, x1, y1, x2, y2 = (xy[t, 0, 0], xy[t, 0, 1], xy[t, 1, 0], xy[t, 1, 1],
                                  xy[t, 2, 0], xy[t, 2, 1])
        z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
        area = canonical_area2(x0, y0, x1, y1, x2, y2)
        if area == 0.0 or not np.isfinite(area):
            box[t, 0], box[t, 1], box[t, 2], box[t, 3] = 0, -1, 0, -1
            continue
        sign = 1.0 if area > 0.0 else -1.0
        inva = 1.0 / (sign * area)
        a0, b0, ox0, oy0, t0 = edge_setup(x1, y1, x2, y2, sign)
        a1, b1, ox1, oy1, t1 = edge_setup(x2, y2, x0, y0, sign)
        a2, b2, ox2, oy2, t2 = edge_setup(x0, y0, x1, y1, sign)
        P[t, 0], P[t, 1], P[t, 2], P[t, 3] = a0, b0, ox0, oy0
        P[t, 4], P[t, 5], P[t, 6], P[t, 7] = a1, b1, ox1, oy1
        P[t, 8], P[t, 9], P[t, 10], P[t, 11] = a2, b2, ox2, oy2
        topleft[t, 0], topleft[t, 1], topleft[t, 2] = t0, t1, t2
        P[t, _Z0], P[t, _Z0 + 1], P[t, _Z0 + 2] = z0, z1, z2
        P[t, _INVA] = inva
        # plane through the three (x, y, z) corners: (A, B, C) = (p1 - p0) x (p2 - p0)
        ux, uy, uz = x1 - x0, y1 - y0, z1 - z0
        vx, vy, vz = x2 - x0, y2 - y0, z2 - z0
        pa = uy * vz - uz * vy
        pb = uz * vx - ux * vz
        pc = ux * vy - uy * vx
        pd = -(pa * x0 + pb * y0 + pc * z0)
        plane[t, 0], plane[t, 1], plane[t, 2], plane[t, 3] = pa, pb, pc, pd
        zx = -pa / pc
        zy = -pb / pc
        P[t, _ZX] = zx
        P[t, _ZY] = zy
        P[t, _ZR0] = z0 - zx * x0 - zy * y0
        # rounding bounds: the incremental walk (one rounding per step, at most
        # width + scan lines steps, on values of the size below) and the depth buffer's
        # expression (edge functions' cancellation relative to the area)
        ny = height * offsets.shape[0] + 2.0
        mag = (abs(z0) + abs(P[t, _ZR0]) + abs(zx) * (abs(x0) + width + 2.0)
               + abs(zy) * (abs(y0) + height + 2.0))
        g_inc = 4.0 * _EPS * mag * (width + ny + 4.0)
        xa = max(abs(x0), max(abs(x1), abs(x2))) + width + 2.0
        ya = max(abs(y0), max(abs(y1), abs(y2))) + height + 2.0
        sa = abs(a0) + abs(a1) + abs(a2)
        sb = abs(b0) + abs(b1) + abs(b2)
        g_exact = 8.0 * _EPS * (sa * ya + sb * xa) * (abs(z0) + abs(z1) + abs(z2)) * inva
        # the plane gradients themselves: cancellation in A, B relative to C
        g_plane = 8.0 * _EPS * ((abs(uy * vz) + abs(uz * vy)) * xa
                                + (abs(uz * vx) + abs(ux * vz)) * ya) / abs(pc)
        P[t, _GUARD] = _GUARD_FACTOR * (g_inc + g_exact + g_plane)
        # edge table
        cx = (x0, x1, x2)
        cy = (y0, y1, y2)
        for k in range(3):
            xa_, ya_ = cx[(k + 1) % 3], cy[(k + 1) % 3]
            xb_, yb_ = cx[(k + 2) % 3], cy[(k + 2) % 3]
            edge_x[t, k, 0] = xa_
            edge_x[t, k, 1] = ya_
            edge_x[t, k, 2] = (xb_ - xa_) / (yb_ - ya_) if yb_ != ya_ else np.inf
        i0, i1, j0, j1 = sample_bbox(
            min(x0, min(x1, x2)), max(x0, max(x1, x2)),
            min(y0, min(y1, y2)), max(y0, max(y1, y2)),
            oxmin, oxmax, oymin, oymax, width, height)
        box[t, 0], box[t, 1], box[t, 2], box[t, 3] = i0, i1, j0, j1
    return P, topleft, plane, edge_x, box


@njit(cache=True, inline="always")
def _edge_bound(x, dxs, a, b, ox, er, tl, j0, j1):
    """First column in [j0, j1 + 1] where the edge's inside test flips, seeded by ``x``.

    For ``b < 0`` (E grows with the column) the first column that is inside; for ``b > 0``
    the first column that is outside (j1 + 1 when none). Exact: the depth buffer's
    expression ``E = er - b (px - ox)``, monotone along the row, stepped from the seed.
    """
    gx = x - dxs
    if not (gx > j0):
        c = j0
    elif gx > j1 + 1.0:
        c = j1 + 1
    else:
        c = int(np.ceil(gx))
    want = b < 0.0
    fc = False
    if c <= j1:
        e = er - b * ((c + dxs) - ox)
        fc = (((e > 0.0) | ((e == 0.0) & tl)) == want)
    if c > j1 or fc:
        while c > j0:
            e = er - b * ((c - 1 + dxs) - ox)
            if (((e > 0.0) | ((e == 0.0) & tl)) == want):
                c -= 1
            else:
                break
    else:
        c += 1
        while c <= j1:
            e = er - b * ((c + dxs) - ox)
            if (((e > 0.0) | ((e == 0.0) & tl)) == want):
                break
            c += 1
    return c


@njit(cache=True, inline="always")
def _exact_z(P, p, px, py):
    """The depth buffer's NDC z of polygon ``p`` at (px, py), bit for bit."""
    e0 = P[p, 0] * (py - P[p, 3]) - P[p, 1] * (px - P[p, 2])
    e1 = P[p, 4] * (py - P[p, 7]) - P[p, 5] * (px - P[p, 6])
    e2 = P[p, 8] * (py - P[p, 11]) - P[p, 9] * (px - P[p, 10])
    return (e0 * P[p, _Z0] + e1 * P[p, _Z0 + 1] + e2 * P[p, _Z0 + 2]) * P[p, _INVA]


@njit(cache=True, inline="always")
def _insertion_sort(order, n, key):
    """Sort ``order[:n]`` by ``key[order]`` in place; linear when already nearly sorted."""
    for u in range(1, n):
        v = order[u]
        kv = key[v]
        w = u - 1
        while w >= 0 and key[order[w]] > kv:
            order[w + 1] = order[w]
            w -= 1
        order[w + 1] = v


@njit(cache=True, parallel=True)
def scan_convert(P, topleft, edge_x, box, et_order, gmin, gmax, dys, row_samples, offsets,
                 width, height, band_h, nthreads, ids, counters, rec_g, rec_flags, rec_ael):
    """Scan-line visibility: the active edge list, spans, flags, incremental depth.

    Parameters
    ----------
    P, topleft, edge_x, box
        From :func:`polygon_table`.
    et_order : (m,) int64
        Polygons sorted by first scan line (the edge table's buckets).
    gmin, gmax : (m,) int64
        First and last scan line of each polygon, sorted as ``et_order``
        (``gmin[u]`` belongs to polygon ``et_order[u]``).
    dys : (ny,) float64
        Distinct sample row offsets; scan line ``g`` is row ``g // ny`` at
        ``y = g // ny + dys[g % ny]``.
    row_samples : (ny, nx) int64
        The samples on each distinct row offset.
    offsets : (S, 2) float64
    width, height, band_h, nthreads : int
        Image size; rows per band; threads (thread t takes bands t, t + T, ...).
    ids : (H * W * S,) int32
        Out: index of the visible polygon per sample ((H, W, S) order), -1 for none.
    counters : (nbands, 8) int64
        Out per band: samples covered, depth evaluations, exact rechecks, spans,
        single-surface samples, overlap samples, scan lines, largest active list.
    rec_g : int
        Recording (``renderlab explain``): the scan line whose active list is copied to
        ``rec_ael``; -1 for none.
    rec_flags : (H * W * S,) int32 or (0,) int32
        Out when non-empty (pre-filled with 0): the number of in/out flags on at each
        sample (its covering surfaces); depth was evaluated where it is above 1. Empty:
        nothing is recorded (a plain render).
    rec_ael : (m + 1, 3) int64 or (0, 3) int64
        Out when non-empty: row 0 holds the active list's length n at scan line
        ``rec_g`` (first sample of the row), rows 1..n the polygon, its first covered
        column and one past its last (-1, -1 when it covers nothing on that row).
    """
    m = P.shape[0]
    S = offsets.shape[0]
    ny = dys.shape[0]
    nx = row_samples.shape[1]
    nbands = (height + band_h - 1) // band_h
    for th in prange(nthreads):
        ex = np.zeros((m, 3))          # edge x at the current scan line, per polygon
        zrow = np.zeros(m)             # plane depth at x = 0 on the current scan line
        lcol = np.zeros(m, np.int64)   # first covered column (left crossing)
        rcol = np.zeros(m, np.int64)   # one past the last covered column (right crossing)
        ordl = np.zeros(m, np.int64)   # active list sorted by left crossing
        ordr = np.zeros(m, np.int64)   # ... and by right crossing
        onpos = np.zeros(m, np.int64)  # position in the on-list (flags)
        onl = np.zeros(m, np.int64)    # polygons whose flag is on
        zc = np.zeros(m)               # incremental depth of the candidates
        for band in range(th, nbands, nthreads):
            r0 = band * band_h
            r1 = min(height, r0 + band_h)
            gs = r0 * ny
            ge = r1 * ny
            covered = 0
            evals = 0
            rechecks = 0
            spans = 0
            single = 0
            overlap = 0
            nlines = 0
            ael_max = 0
            # polygons already active at the band's first scan line, then the bucket pointer
            nact = 0
            ptr = np.searchsorted(gmin, gs)
            for u in range(ptr):
                if gmax[u] >= gs:
                    p = et_order[u]
                    ordl[nact] = p
                    ordr[nact] = p
                    nact += 1
            newfrom = 0
            prev_py = 0.0
            for g in range(gs, ge):
                i = g // ny
                r = g - i * ny
                py = i + dys[r]
                # drop finished polygons, keeping the order of the rest
                w = 0
                for u in range(nact):
                    p = ordl[u]
                    if box[p, 1] * ny + ny - 1 >= g:
                        ordl[w] = p
                        w += 1
                w2 = 0
                for u in range(nact):
                    p = ordr[u]
                    if box[p, 1] * ny + ny - 1 >= g:
                        ordr[w2] = p
                        w2 += 1
                nact = w
                # incremental update of the surviving edges (x += dx/dy, z row += -B/C)
                if g > gs:
                    step = py - prev_py
                    for u in range(nact):
                        p = ordl[u]
                        for k in range(3):
                            ex[p, k] += edge_x[p, k, 2] * step
                        zrow[p] += P[p, _ZY] * step
                newfrom = nact
                if g == gs:
                    newfrom = 0
                # new polygons from the edge table
                while ptr < m and gmin[ptr] <= g:
                    p = et_order[ptr]
                    if gmax[ptr] >= g:
                        ordl[nact] = p
                        ordr[nact] = p
                        nact += 1
                    ptr += 1
                for u in range(newfrom, nact):
                    p = ordl[u]
                    for k in range(3):
                        ex[p, k] = edge_x[p, k, 0] + (py - edge_x[p, k, 1]) * edge_x[p, k, 2]
                    zrow[p] = P[p, _ZR0] + P[p, _ZY] * py
                prev_py = py
                nlines += 1
                if nact > ael_max:
                    ael_max = nact
                if nact == 0:
                    continue
                for q in range(nx):
                    s = row_samples[r, q]
                    dxs = offsets[s, 0]
                    base = i * width * S + s
                    # exact crossings of every active polygon on this sample row
                    for u in range(nact):
                        p = ordl[u]
                        j0 = box[p, 2]
                        j1 = box[p, 3]
                        lo = j0
                        hi = j1 + 1
                        if box[p, 0] > i or box[p, 1] < i:
                            hi = lo
                        for k in range(3):
                            if hi <= lo:
                                break
                            a = P[p, 4 * k]
                            b = P[p, 4 * k + 1]
                            ox = P[p, 4 * k + 2]
                            er = a * (py - P[p, 4 * k + 3])
                            tl = topleft[p, k]
                            if b == 0.0:
                                e = er - b * ((j0 + dxs) - ox)
                                if not ((e > 0.0) | ((e == 0.0) & tl)):
                                    hi = lo
                            elif b < 0.0:
                                c = _edge_bound(ex[p, k], dxs, a, b, ox, er, tl, j0, j1)
                                if c > lo:
                                    lo = c
                            else:
                                c = _edge_bound(ex[p, k], dxs, a, b, ox, er, tl, j0, j1)
                                if c < hi:
                                    hi = c
                        if hi <= lo:
                            hi = lo = -1      # empty on this row
                        lcol[p] = lo
                        rcol[p] = hi
                        covered += hi - lo
                    _insertion_sort(ordl, nact, lcol)
                    _insertion_sort(ordr, nact, rcol)
                    if g == rec_g and q == 0 and rec_ael.shape[0] > 0:
                        rec_ael[0, 0] = nact
                        for u in range(nact):
                            p = ordl[u]
                            rec_ael[u + 1, 0] = p
                            rec_ael[u + 1, 1] = lcol[p]
                            rec_ael[u + 1, 2] = rcol[p]
                    # walk the crossings left to right; flags on between them
                    a_ = 0
                    b_ = 0
                    non = 0
                    while True:
                        while a_ < nact and lcol[ordl[a_]] < 0:
                            a_ += 1
                        while b_ < nact and rcol[ordr[b_]] < 0:
                            b_ += 1
                        big = width + 2
                        cl = lcol[ordl[a_]] if a_ < nact else big
                        cr = rcol[ordr[b_]] if b_ < nact else big
                        c = min(cl, cr)
                        if c >= big:
                            break
                        while b_ < nact and (rcol[ordr[b_]] < 0 or rcol[ordr[b_]] == c):
                            p = ordr[b_]
                            if rcol[p] >= 0:
                                # flag off
                                v = onpos[p]
                                non -= 1
                                last = onl[non]
                                onl[v] = last
                                onpos[last] = v
                            b_ += 1
                        while a_ < nact and (lcol[ordl[a_]] < 0 or lcol[ordl[a_]] == c):
                            p = ordl[a_]
                            if lcol[p] >= 0:
                                # flag on
                                onl[non] = p
                                onpos[p] = non
                                non += 1
                            a_ += 1
                        if non == 0:
                            continue
                        while a_ < nact and lcol[ordl[a_]] < 0:
                            a_ += 1
                        while b_ < nact and rcol[ordr[b_]] < 0:
                            b_ += 1
                        cl = lcol[ordl[a_]] if a_ < nact else big
                        cr = rcol[ordr[b_]] if b_ < nact else big
                        nc = min(cl, cr)
                        spans += 1
                        if rec_flags.shape[0] > 0:
                            for j in range(c, nc):
                                rec_flags[base + j * S] = non
                        if non == 1:
                            # one flag on: the surface is known, no depth
                            p = onl[0]
                            for j in range(c, nc):
                                ids[base + j * S] = p
                            single += nc - c
                            continue
                        overlap += nc - c
                        for v in range(non):
                            p = onl[v]
                            zc[v] = zrow[p] + P[p, _ZX] * (c + dxs)
                        for j in range(c, nc):
                            best = 0
                            zb = zc[0]
                            for v in range(1, non):
                                if zc[v] < zb:
                                    zb = zc[v]
                                    best = v
                            evals += non
                            gb = P[onl[best], _GUARD]
                            close = False
                            for v in range(non):
                                if v != best and zc[v] - zb <= gb + P[onl[v], _GUARD]:
                                    close = True
                                    break
                            win = onl[best]
                            if close:
                                # near a tie: the depth buffer's own values decide
                                px = j + dxs
                                win = -1
                                zw = np.inf
                                for v in range(non):
                                    p = onl[v]
                                    if zc[v] - zb <= gb + P[p, _GUARD]:
                                        zz = _exact_z(P, p, px, py)
                                        rechecks += 1
                                        if zz < zw or (zz == zw and p < win) or win < 0:
                                            zw = zz
                                            win = p
                            ids[base + j * S] = win
                            for v in range(non):
                                zc[v] += P[onl[v], _ZX]
            counters[band, 0] = covered
            counters[band, 1] = evals
            counters[band, 2] = rechecks
            counters[band, 3] = spans
            counters[band, 4] = single
            counters[band, 5] = overlap
            counters[band, 6] = nlines
            counters[band, 7] = ael_max


def _scan(tris: TriangleList, record: dict | None = None, row: int = -1):
    """Run the scan-line kernel on a TriangleList: ids (H, W, S) int32 and counters.

    With ``record`` a dict, also fills it (see :func:`scanline`) for pixel row ``row``.
    """
    h, w = tris.height, tris.width
    offsets = np.ascontiguousarray(tris.offsets, np.float64)
    s = len(offsets)
    ids = np.full((h, w, s), -1, np.int32)
    counters = np.zeros((max(1, h), 8), np.int64)
    m = len(tris)
    dys, inv = np.unique(offsets[:, 1], return_inverse=True)
    ny = len(dys)
    per_row = np.bincount(inv.ravel(), minlength=ny)
    if m == 0 or h * w == 0 or not np.all(per_row == per_row[0]):
        if m and h * w:
            raise ValueError("sample pattern must have the same count on every row")
        if record is not None:
            record.update(flags_on=np.zeros((h, w, s), np.int32), row=int(row),
                          ael_tri=np.zeros(0, np.int64), ael_cols=np.zeros((0, 2), np.int64),
                          tri_face=tris.face.copy(), tri_xy=tris.xy.copy())
        return ids, counters.sum(axis=0)
    row_samples = np.stack([np.flatnonzero(inv.ravel() == r) for r in range(ny)]).astype(np.int64)
    P, topleft, _plane, edge_x, box = polygon_table(
        np.ascontiguousarray(tris.xy, np.float64), np.ascontiguousarray(tris.z, np.float64),
        offsets, w, h)
    valid = box[:, 0] <= box[:, 1]
    g0 = np.where(valid, box[:, 0] * ny, np.iinfo(np.int64).max // 4)
    g1 = np.where(valid, box[:, 1] * ny + ny - 1, -1)
    et_order = np.argsort(g0, kind="stable").astype(np.int64)
    gmin = np.ascontiguousarray(g0[et_order])
    gmax = np.ascontiguousarray(g1[et_order])
    nthreads = numba.get_num_threads()
    band_h = max(1, min(32, -(-h // (4 * nthreads))))
    nbands = -(-h // band_h)
    counters = np.zeros((nbands, 8), np.int64)
    on = record is not None
    rec_flags = np.zeros(h * w * s if on else 0, np.int32)
    rec_ael = np.zeros((m + 1 if on else 0, 3), np.int64)
    rec_g = int(row) * ny if on and 0 <= row < h else -1
    scan_convert(P, topleft, edge_x, box, et_order, gmin, gmax, dys.astype(np.float64),
                 row_samples, offsets, w, h, band_h, nthreads, ids.reshape(-1), counters,
                 rec_g, rec_flags, rec_ael)
    if on:
        n = int(rec_ael[0, 0]) if rec_g >= 0 else 0
        record.update(flags_on=rec_flags.reshape(h, w, s), row=int(row),
                      ael_tri=rec_ael[1:n + 1, 0].copy(), ael_cols=rec_ael[1:n + 1, 1:].copy(),
                      tri_face=tris.face.copy(), tri_xy=tris.xy.copy())
    c = counters.sum(axis=0)
    c[7] = counters[:, 7].max()
    return ids, c


def scanline(geometry, camera, front_mask=None, samples: int = 1,
             record: dict | None = None) -> FragmentBuffer:
    """Render visibility with the scan-line method.

    Parameters
    ----------
    geometry : Geometry
        World-space mesh: ``vertices`` (nv, 3), ``faces`` (nf, 3).
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces to keep (back-face culling done by the caller); None keeps every face.
    samples : int
        Samples per pixel (``raster.samples.SUPPORTED_SAMPLES``).
    record : dict, optional
        ``renderlab explain`` (``render(record=True)``): read ``record["row"]`` (pixel row,
        default the middle) and fill ``flags_on`` (H, W, S) int32 (flags on per sample:
        depth was evaluated where > 1, saved elsewhere), ``ael_tri`` (n,) int64 (the active
        list at that row's first scan line, screen-triangle indices), ``ael_cols`` (n, 2)
        int64 (first covered column, one past the last; -1 when none), ``tri_face`` (m,)
        and ``tri_xy`` (m, 3, 2) (the screen triangles). None: nothing recorded.

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S) int32, ``depth`` (H, W, S) float32, ``bary`` (H, W, S, 2)
        float32, equal to the depth buffer's where the same triangle wins; ``stats``: the
        setup counters plus ``method`` ('scanline'), ``samples_covered``,
        ``depth_evaluations``, ``depth_evaluations_saved``, ``depth_rechecks``, ``spans``,
        ``single_surface_samples``, ``overlap_samples``, ``scan_lines``, ``ael_max``.
    """
    tris = triangle_list(geometry, camera, front_mask, samples)
    row = -1
    if record is not None:
        row = record.get("row")
        row = tris.height // 2 if row is None else int(row)
    ids, c = _scan(tris, record, row)
    covered = int(c[0])
    stats = {
        "method": "scanline",
        "samples_covered": covered,
        "depth_evaluations": int(c[1]),
        "depth_evaluations_saved": covered - int(c[1]),
        "depth_rechecks": int(c[2]),
        "spans": int(c[3]),
        "single_surface_samples": int(c[4]),
        "overlap_samples": int(c[5]),
        "scan_lines": int(c[6]),
        "ael_max": int(c[7]),
    }
    return fragments_from_ids(tris, ids, stats)


METHOD = Method("scanline", "visibility", scanline,
                "scan-line: edge table, active edge list, in/out flags; depth only where "
                "spans overlap (section 5.1.4)", produces=frozenset({"record"}),
                figures=("scanline_row", "scanline_coherence"),
                explain="renderlab.explain.scanline")


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
