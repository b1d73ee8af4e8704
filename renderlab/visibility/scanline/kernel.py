"""The fast path of the scan-line method: the course's steps (:mod:`.reference`) compiled,
parallel over bands of scan lines, with the depth buffer's exactness.

Each step of the chapter is one function here:

- :func:`polygon_table` and :func:`edge_table`: the per-polygon plane, its incremental
  depth gradients and a rounding bound, over the raster core's edge table
  (:func:`renderlab.raster.core.table_of`); each edge's end point and inverse slope;
- :func:`_advance_active_list`: per scan line, drop the finished polygons, step the
  crossings of the rest (``x += dx/dy``, coherence), add the new ones from the edge table;
- :func:`_span_on_row`: a polygon's covered columns on one sample row;
- :func:`_walk_flags` with :func:`_flag_on` / :func:`_flag_off`: the in/out flags from
  left to right, the surface taken as known where one flag is on;
- :func:`_nearest_in_span`: depth, only where more than one flag is on.

Exactness (what renderlab adds to the course)
---------------------------------------------
*Coverage.* A crossing's x only seeds the search: the sample column where a polygon's
span starts (ends) is decided with the raster core's inside test
(:func:`renderlab.raster.core.edge_inside`, the canonical-edge top-left rule, the same
float64 expressions as the depth buffer). Along a sample row each edge's test is monotone
in the column (``E = er - b (px - ox)`` is a monotone function of ``px`` in IEEE
arithmetic, ``px`` a monotone function of the column), so for every edge the first column
where its test flips is found exactly by stepping from the seed, and a polygon's covered
columns are the intersection of its three edges' half-lines, clipped to the depth
buffer's :func:`renderlab.raster.setup.sample_bbox`. Hence every polygon covers exactly
the samples the depth buffer covers (``samples_covered`` equals the depth buffer's).

*Depth.* The incremental depths drift (about one ulp per step) and differ in rounding
from the depth buffer's NDC z, which is evaluated directly from the edge functions. Each
polygon carries a bound ``guard`` on that difference (rounding of the incremental walk
over the whole image plus the rounding of the depth buffer's expression, times 8). When
the nearest candidate is nearer than every other by more than the sum of their guards,
it is the depth buffer's winner too. Otherwise (near an intersection line, or coplanar
faces) the close candidates are re-evaluated exactly with the depth buffer's expression
(:func:`renderlab.raster.core.depth_at`) and the smallest wins, ties to the earlier
triangle in submission order: the depth buffer's "first drawn wins" (its test is strict
``<``). So the result equals the depth buffer's ``prim`` on every sample, even for exact
ties (coincident coplanar faces), as long as the guard holds; ``depth_rechecks`` counts
those exact evaluations.

Counters
--------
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

from renderlab.raster.core import covers, depth_at, edge_inside, nearer, table_of
from renderlab.raster.setup import triangle_bbox
from renderlab.raster.triangles import TriangleList
from renderlab.tolerances import TOL

__all__ = ["polygon_table", "edge_table", "scan_convert", "scan"]

#: Columns of the polygon table ``P`` (m, _NP): the plane's depth gradients ``-A/C`` and
#: ``-B/C``, its depth at raster (0, 0), and the rounding bound.
_ZX, _ZY, _ZR0, _GUARD = 0, 1, 2, 3
_NP = 4
_EPS = np.finfo(np.float64).eps
#: Safety factor on the rounding bounds of the depth comparison (``TOL.depth_guard_factor``).
_GUARD_FACTOR = TOL.depth_guard_factor


@njit(cache=True)
def polygon_table(xy, z, E, inva, valid, offsets, width, height):
    """The polygon table: each polygon's plane, incremental depth and bounds.

    Parameters
    ----------
    xy, z : (m, 3, 2) and (m, 3) float64
        The polygons' raster corners and the corners' NDC z.
    E, inva, valid
        The raster core's table (:func:`renderlab.raster.core.table_of`): its edge
        functions, ``1 / (2 |area|)`` and whether it covers anything.
    offsets : (S, 2) float64
        Sample offsets.
    width, height : int

    Returns
    -------
    P : (m, 4) float64
        Per polygon: the plane's depth gradients ``-A/C`` and ``-B/C``, its depth at
        raster (0, 0), and ``guard`` (bound on |incremental depth - depth buffer's depth|).
    plane : (m, 4) float64
        ``A, B, C, D`` of ``A x + B y + C z + D = 0`` (raster x, y; NDC z).
    box : (m, 4) int64
        Sample bounding box ``i0, i1, j0, j1`` (the depth buffer's ``sample_bbox``); empty
        (``i0 > i1``) for degenerate triangles.
    """
    m = xy.shape[0]
    P = np.zeros((m, _NP))
    plane = np.zeros((m, 4))
    box = np.zeros((m, 4), np.int64)
    oxmin = offsets[:, 0].min()
    oxmax = offsets[:, 0].max()
    oymin = offsets[:, 1].min()
    oymax = offsets[:, 1].max()
    for t in range(m):
        if not valid[t]:
            box[t, 0], box[t, 1], box[t, 2], box[t, 3] = 0, -1, 0, -1
            continue
        x0, y0, x1, y1, x2, y2 = (xy[t, 0, 0], xy[t, 0, 1], xy[t, 1, 0], xy[t, 1, 1],
                                  xy[t, 2, 0], xy[t, 2, 1])
        z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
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
        sa = abs(E[t, 0, 0]) + abs(E[t, 1, 0]) + abs(E[t, 2, 0])
        sb = abs(E[t, 0, 1]) + abs(E[t, 1, 1]) + abs(E[t, 2, 1])
        g_exact = 8.0 * _EPS * (sa * ya + sb * xa) * (abs(z0) + abs(z1) + abs(z2)) * inva[t]
        # the plane gradients themselves: cancellation in A, B relative to C
        g_plane = 8.0 * _EPS * ((abs(uy * vz) + abs(uz * vy)) * xa
                                + (abs(uz * vx) + abs(ux * vz)) * ya) / abs(pc)
        P[t, _GUARD] = _GUARD_FACTOR * (g_inc + g_exact + g_plane)
        i0, i1, j0, j1 = triangle_bbox(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin, oymax,
                                       width, height)
        box[t, 0], box[t, 1], box[t, 2], box[t, 3] = i0, i1, j0, j1
    return P, plane, box


@njit(cache=True)
def edge_table(xy, valid):
    """The edge table: for each edge of each polygon an end point and the inverse slope.

    Parameters
    ----------
    xy : (m, 3, 2) float64
    valid : (m,) bool

    Returns
    -------
    edge_x : (m, 3, 3) float64
        Edge k (opposite corner k): ``xa, ya`` and ``dx/dy`` (inf for a horizontal edge);
        the pointer to its polygon is the row.
    """
    m = xy.shape[0]
    edge_x = np.zeros((m, 3, 3))
    for t in range(m):
        if not valid[t]:
            continue
        for k in range(3):
            xa, ya = xy[t, (k + 1) % 3, 0], xy[t, (k + 1) % 3, 1]
            xb, yb = xy[t, (k + 2) % 3, 0], xy[t, (k + 2) % 3, 1]
            edge_x[t, k, 0] = xa
            edge_x[t, k, 1] = ya
            edge_x[t, k, 2] = (xb - xa) / (yb - ya) if yb != ya else np.inf
    return edge_x


# ----------------------------------------------------------------------- active edge list
@njit(cache=True)
def _drop_finished(order, n, box, ny, g):
    """Keep in ``order[:n]``, in order, the polygons whose last scan line is ``g`` or
    later; their count."""
    w = 0
    for u in range(n):
        p = order[u]
        if box[p, 1] * ny + ny - 1 >= g:
            order[w] = p
            w += 1
    return w


@njit(cache=True)
def _advance_active_list(g, gs, py, prev_py, ny, nact, ptr, ordl, ordr, box, gmin, gmax,
                         et_order, edge_x, P, ex, zrow):
    """The active edge list at scan line ``g`` (``y = py``) from the one at the scan line
    before (``prev_py``; ``gs``: the band's first): finished polygons dropped, the
    survivors' crossings stepped (``x += dx/dy``, plane depth ``+= -B/C``), new polygons
    added from the edge table. Returns the list's length and the edge table's pointer."""
    n = _drop_finished(ordl, nact, box, ny, g)
    _drop_finished(ordr, nact, box, ny, g)
    nact = n
    newfrom = 0
    if g > gs:
        step = py - prev_py
        for u in range(nact):
            p = ordl[u]
            for k in range(3):
                ex[p, k] += edge_x[p, k, 2] * step
            zrow[p] += P[p, _ZY] * step
        newfrom = nact
    while ptr < gmin.shape[0] and gmin[ptr] <= g:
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
    return nact, ptr


@njit(cache=True)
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
        fc = edge_inside(er - b * ((c + dxs) - ox), tl) == want
    if c > j1 or fc:
        while c > j0:
            if edge_inside(er - b * ((c - 1 + dxs) - ox), tl) == want:
                c -= 1
            else:
                break
    else:
        c += 1
        while c <= j1:
            if edge_inside(er - b * ((c + dxs) - ox), tl) == want:
                break
            c += 1
    return c


@njit(cache=True)
def _span_on_row(p, i, py, dxs, E, TL, box, ex):
    """Polygon ``p``'s covered columns ``[lo, hi)`` on the sample row ``y = py`` of pixel
    row ``i`` (sample column offset ``dxs``), seeded by its crossings ``ex``; (-1, -1)
    when it covers nothing there."""
    j0 = box[p, 2]
    j1 = box[p, 3]
    lo = j0
    hi = j1 + 1
    if box[p, 0] > i or box[p, 1] < i:
        hi = lo
    for k in range(3):
        if hi <= lo:
            break
        b = E[p, k, 1]
        ox = E[p, k, 2]
        er = E[p, k, 0] * (py - E[p, k, 3])
        tl = TL[p, k]
        if b == 0.0:
            if not edge_inside(er - b * ((j0 + dxs) - ox), tl):
                hi = lo
        elif b < 0.0:
            lo = max(lo, _edge_bound(ex[p, k], dxs, E[p, k, 0], b, ox, er, tl, j0, j1))
        else:
            hi = min(hi, _edge_bound(ex[p, k], dxs, E[p, k, 0], b, ox, er, tl, j0, j1))
    if hi <= lo:
        return -1, -1
    return lo, hi


@njit(cache=True)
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


# ------------------------------------------------------------------------- in/out flags
@njit(cache=True)
def _flag_on(p, onl, onpos, non):
    """Turn polygon ``p``'s flag on: append it to the on-list ``onl[:non]``."""
    onl[non] = p
    onpos[p] = non
    return non + 1


@njit(cache=True)
def _flag_off(p, onl, onpos, non):
    """Turn polygon ``p``'s flag off: the on-list's last entry takes its place."""
    v = onpos[p]
    non -= 1
    last = onl[non]
    onl[v] = last
    onpos[last] = v
    return non


@njit(cache=True)
def _next_crossing(a_, b_, nact, ordl, ordr, lcol, rcol, big):
    """Skip the polygons empty on the row; the next crossing column (``big``: none)."""
    while a_ < nact and lcol[ordl[a_]] < 0:
        a_ += 1
    while b_ < nact and rcol[ordr[b_]] < 0:
        b_ += 1
    cl = lcol[ordl[a_]] if a_ < nact else big
    cr = rcol[ordr[b_]] if b_ < nact else big
    return a_, b_, min(cl, cr)


@njit(cache=True)
def _nearest_in_span(c, nc, non, onl, zc, zrow, P, E, TL, inva, z, dxs, py, base, S, ids):
    """Depth where more than one flag is on: columns ``[c, nc)`` of the on-list's
    polygons, incrementally (``z' = z - A/C``); near a tie the depth buffer's own values
    decide. Returns (incremental evaluations, exact rechecks)."""
    evals = 0
    rechecks = 0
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
            px = j + dxs
            win = -1
            zw = np.inf
            for v in range(non):
                p = onl[v]
                if zc[v] - zb <= gb + P[p, _GUARD]:
                    e = covers(E, TL, p, px, py)
                    zz = depth_at(z, inva, p, e[1], e[2], e[3])
                    rechecks += 1
                    if win < 0 or nearer(zz, p, zw, win):
                        zw = zz
                        win = p
        ids[base + j * S] = win
        for v in range(non):
            zc[v] += P[onl[v], _ZX]
    return evals, rechecks


@njit(cache=True)
def _walk_flags(nact, ordl, ordr, lcol, rcol, onl, onpos, zc, zrow, P, E, TL, inva, z, dxs,
                py, base, S, width, ids, rec_flags):
    """Walk one sample row's crossings left to right, turning flags on and off; between
    two crossings one flag on names the surface, several call :func:`_nearest_in_span`.

    Returns
    -------
    spans, single, overlap, evals, rechecks : int
    """
    a_ = 0
    b_ = 0
    non = 0
    big = width + 2
    spans = single = overlap = evals = rechecks = 0
    while True:
        a_, b_, c = _next_crossing(a_, b_, nact, ordl, ordr, lcol, rcol, big)
        if c >= big:
            break
        while b_ < nact and (rcol[ordr[b_]] < 0 or rcol[ordr[b_]] == c):
            if rcol[ordr[b_]] >= 0:
                non = _flag_off(ordr[b_], onl, onpos, non)
            b_ += 1
        while a_ < nact and (lcol[ordl[a_]] < 0 or lcol[ordl[a_]] == c):
            if lcol[ordl[a_]] >= 0:
                non = _flag_on(ordl[a_], onl, onpos, non)
            a_ += 1
        if non == 0:
            continue
        a_, b_, nc = _next_crossing(a_, b_, nact, ordl, ordr, lcol, rcol, big)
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
        ev, rc = _nearest_in_span(c, nc, non, onl, zc, zrow, P, E, TL, inva, z, dxs, py,
                                  base, S, ids)
        evals += ev
        rechecks += rc
    return spans, single, overlap, evals, rechecks


# ------------------------------------------------------------------------------ the scan
@njit(cache=True, parallel=True)
def scan_convert(P, E, TL, inva, z, edge_x, box, et_order, gmin, gmax, dys, row_samples,
                 offsets, width, height, band_h, nthreads, ids, counters, rec_g, rec_flags,
                 rec_ael):
    """Scan-line visibility: the active edge list, spans, flags, incremental depth.

    Parameters
    ----------
    P, box
        From :func:`polygon_table`.
    E, TL, inva, z
        The raster core's table and the corners' NDC z.
    edge_x
        From :func:`edge_table`.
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
            covered = evals = rechecks = spans = single = overlap = nlines = ael_max = 0
            # polygons already active at the band's first scan line, then the bucket pointer
            nact = 0
            ptr = np.searchsorted(gmin, gs)
            for u in range(ptr):
                if gmax[u] >= gs:
                    ordl[nact] = et_order[u]
                    ordr[nact] = et_order[u]
                    nact += 1
            prev_py = 0.0
            for g in range(gs, r1 * ny):
                i = g // ny
                r = g - i * ny
                py = i + dys[r]
                nact, ptr = _advance_active_list(g, gs, py, prev_py, ny, nact, ptr, ordl,
                                                 ordr, box, gmin, gmax, et_order, edge_x, P,
                                                 ex, zrow)
                prev_py = py
                nlines += 1
                ael_max = max(ael_max, nact)
                if nact == 0:
                    continue
                for q in range(nx):
                    s = row_samples[r, q]
                    dxs = offsets[s, 0]
                    base = i * width * S + s
                    for u in range(nact):
                        p = ordl[u]
                        lcol[p], rcol[p] = _span_on_row(p, i, py, dxs, E, TL, box, ex)
                        covered += rcol[p] - lcol[p]
                    _insertion_sort(ordl, nact, lcol)
                    _insertion_sort(ordr, nact, rcol)
                    if g == rec_g and q == 0 and rec_ael.shape[0] > 0:
                        rec_ael[0, 0] = nact
                        for u in range(nact):
                            p = ordl[u]
                            rec_ael[u + 1, 0] = p
                            rec_ael[u + 1, 1] = lcol[p]
                            rec_ael[u + 1, 2] = rcol[p]
                    sp, si, ov, ev, rc = _walk_flags(nact, ordl, ordr, lcol, rcol, onl,
                                                     onpos, zc, zrow, P, E, TL, inva, z, dxs,
                                                     py, base, S, width, ids, rec_flags)
                    spans += sp
                    single += si
                    overlap += ov
                    evals += ev
                    rechecks += rc
            counters[band, 0] = covered
            counters[band, 1] = evals
            counters[band, 2] = rechecks
            counters[band, 3] = spans
            counters[band, 4] = single
            counters[band, 5] = overlap
            counters[band, 6] = nlines
            counters[band, 7] = ael_max


def scan(tris: TriangleList, row: int | None = None):
    """Run the scan-line kernel on a TriangleList.

    Parameters
    ----------
    tris : TriangleList
    row : int, optional
        Record (``renderlab explain``) the flags and the active list at this pixel row;
        None records nothing.

    Returns
    -------
    ids : (H, W, S) int32
        The visible polygon (index into ``tris``) per sample, -1 for none.
    counters : (8,) int64
        See :func:`scan_convert` (summed over bands; the largest active list is the
        bands' largest).
    recorded : tuple or None
        With ``row``: ``flags_on`` (H, W, S) int32, ``ael_tri`` (n,) int64 and
        ``ael_cols`` (n, 2) int64 (see :func:`renderlab.visibility.scanline.scanline`).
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
        recorded = None
        if row is not None:
            recorded = (np.zeros((h, w, s), np.int32), np.zeros(0, np.int64),
                        np.zeros((0, 2), np.int64))
        return ids, counters.sum(axis=0), recorded
    row_samples = np.stack([np.flatnonzero(inv.ravel() == r) for r in range(ny)]).astype(np.int64)
    xy = np.ascontiguousarray(tris.xy, np.float64)
    E, TL, inva, valid, z = table_of(tris)
    P, _plane, box = polygon_table(xy, z, E, inva, valid, offsets, w, h)
    edge_x = edge_table(xy, valid)
    g0 = np.where(valid, box[:, 0] * ny, np.iinfo(np.int64).max // 4)
    g1 = np.where(valid, box[:, 1] * ny + ny - 1, -1)
    et_order = np.argsort(g0, kind="stable").astype(np.int64)
    gmin = np.ascontiguousarray(g0[et_order])
    gmax = np.ascontiguousarray(g1[et_order])
    nthreads = numba.get_num_threads()
    band_h = max(1, min(32, -(-h // (4 * nthreads))))
    nbands = -(-h // band_h)
    counters = np.zeros((nbands, 8), np.int64)
    on = row is not None
    rec_flags = np.zeros(h * w * s if on else 0, np.int32)
    rec_ael = np.zeros((m + 1 if on else 0, 3), np.int64)
    rec_g = int(row) * ny if on and 0 <= row < h else -1
    scan_convert(P, E, TL, inva, z, edge_x, box, et_order, gmin, gmax, dys.astype(np.float64),
                 row_samples, offsets, w, h, band_h, nthreads, ids.reshape(-1), counters,
                 rec_g, rec_flags, rec_ael)
    recorded = None
    if on:
        n = int(rec_ael[0, 0]) if rec_g >= 0 else 0
        recorded = (rec_flags.reshape(h, w, s), rec_ael[1:n + 1, 0].copy(),
                    rec_ael[1:n + 1, 1:].copy())
    c = counters.sum(axis=0)
    c[7] = counters[:, 7].max()
    return ids, c, recorded


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
