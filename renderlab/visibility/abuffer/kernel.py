"""The A-buffer's fast path: the lists of :mod:`.reference`, built band by band in compiled
code with the hidden fragments dropped while they are built.

The steps, as the chapter names them, and where they are here:

1. **Each pixel references a list of surfaces** (fragments): a fragment is one screen
   triangle in one pixel, with its *surface identifier* (the triangle), its *depth* (the
   plane's NDC z at the pixel centre) and its *percent of area coverage* (the coverage
   mask: bit ``s`` set where the triangle covers sample ``s``, the raster core's inside
   test, :func:`renderlab.raster.core.covers`). The *opacity* is the face's. Triangles
   arrive in submission order, one band of rows at a time (:func:`_arrive`).
2. **Depth and opacity determine the colour**: a fragment whose every covered sample
   already sees a nearer opaque one can never show; it is dropped when it arrives, or at
   the end of the band if a nearer opaque one arrived after it (:func:`_emit`).
3. **The lists in depth order** (front to back, ties in submission order), written into
   flat arrays (CSR: ``pixel_start`` is the "pointer to the next surface") and, per
   sample, the nearest covering fragment: with only opaque faces, the depth buffer's
   answer (:func:`_emit`, :func:`build_lists`, :func:`gather_bands`).

A band whose triangles are all opaque keeps no lists while it is built: with nothing to
see through, a pixel keeps exactly the nearest opaque fragment of each of its samples, so
the band is a depth buffer per sample (:func:`_arrive_opaque`) and its lists are read off
it (:func:`_emit_opaque`, :func:`_emit_opaque1` for one sample at the pixel centre). A NaN
depth sends the band to the general path, whose rule for it (a NaN fragment is never
hidden and never the nearest) the depth buffer per sample cannot hold.

Storage follows the visible layers, not the depth complexity: the kept lists plus one
band's lists per thread.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from renderlab.raster.core import covers, depth_at
from renderlab.raster.pixel_area import MAX_VERTICES, pixel_area
from renderlab.raster.rasterize import _span
from renderlab.raster.setup import sample_bbox
from renderlab.tolerances import TOL

__all__ = ["sample_boxes", "bin_bands", "build_lists", "gather_bands", "fragment_lists",
           "BAND_H"]

#: Rows per band: the unit of parallel work (a band owns its pixels, no write races).
BAND_H = 8
#: Triangles at least this many pixels wide get per-row column spans (a speed-up only).
_SPAN_MIN_WIDTH = 6
#: No opaque fragment at a sample yet.
_NONE = 2147483647
_OVERLAP = TOL.coverage_overlap


# --------------------------------------------------------------------------- setup
@njit(cache=True, parallel=True)
def sample_boxes(xy, valid, offsets, width, height, bbox):
    """The pixels whose samples each triangle may cover.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners.
    valid : (m,) bool
        From :func:`renderlab.raster.core.triangle_table`.
    offsets : (S, 2) float64
    width, height : int
    bbox : (m, 4) int32
        Out: inclusive rows i0, i1 and columns j0, j1 (empty, i0 > i1, where not valid).
    """
    oxmin = offsets[:, 0].min()
    oxmax = offsets[:, 0].max()
    oymin = offsets[:, 1].min()
    oymax = offsets[:, 1].max()
    for t in prange(xy.shape[0]):
        if not valid[t]:
            bbox[t, 0], bbox[t, 1], bbox[t, 2], bbox[t, 3] = 0, -1, 0, -1
            continue
        x0, x1, x2 = xy[t, 0, 0], xy[t, 1, 0], xy[t, 2, 0]
        y0, y1, y2 = xy[t, 0, 1], xy[t, 1, 1], xy[t, 2, 1]
        i0, i1, j0, j1 = sample_bbox(min(x0, min(x1, x2)), max(x0, max(x1, x2)),
                                     min(y0, min(y1, y2)), max(y0, max(y1, y2)),
                                     oxmin, oxmax, oymin, oymax, width, height)
        bbox[t, 0], bbox[t, 1], bbox[t, 2], bbox[t, 3] = i0, i1, j0, j1


@njit(cache=True)
def bin_bands(bbox, band_h, nbands):
    """Triangles per band of rows, in submission order: (band_ptr (nb+1,), items)."""
    m = bbox.shape[0]
    cnt = np.zeros(nbands + 1, np.int64)
    for t in range(m):
        if bbox[t, 0] <= bbox[t, 1] and bbox[t, 2] <= bbox[t, 3]:
            for b in range(bbox[t, 0] // band_h, bbox[t, 1] // band_h + 1):
                cnt[b + 1] += 1
    for b in range(nbands):
        cnt[b + 1] += cnt[b]
    pos = cnt[:-1].copy()
    items = np.empty(cnt[nbands], np.int32)
    for t in range(m):
        if bbox[t, 0] <= bbox[t, 1] and bbox[t, 2] <= bbox[t, 3]:
            for b in range(bbox[t, 0] // band_h, bbox[t, 1] // band_h + 1):
                items[pos[b]] = t
                pos[b] += 1
    return cnt, items


# --------------------------------------------------------------------------- small steps
@njit(cache=True)
def _columns(E, t, py, dxs, jl, jr):
    """Narrow ``jl..jr`` to the columns whose sample ``(j + dxs, py)`` may be inside
    triangle ``t``: the rasterizer's span of each edge
    (:func:`renderlab.raster.rasterize._span`)."""
    for k in range(3):
        jl, jr = _span(E[t, k, 0] * (py - E[t, k, 3]), E[t, k, 0], E[t, k, 1], E[t, k, 2],
                       dxs, jl, jr)
    return jl, jr


@njit(cache=True)
def _plane_z(tab, t, px, py):
    """NDC z of triangle ``t``'s plane at ``(px, py)``, covered or not (raster core)."""
    E, TL, inva, zc = tab
    _, e0, e1, e2 = covers(E, TL, t, px, py)
    return depth_at(zc, inva, t, e0, e1, e2)


@njit(cache=True)
def _seen(z, t, oz, ot):
    """Whether a fragment of triangle ``t`` at depth ``z`` shows at a sample whose nearest
    opaque fragment is ``(oz, ot)``: none there, nearer or as near and listed no later, or
    a NaN depth (never hidden)."""
    return ot == _NONE or z < oz or (z == oz and t <= ot) or not (z == z)


@njit(cache=True)
def _list_start(loc, in_place, i, j, r0, width, nloc):
    """Pixel ``(i, j)``'s index in its band and in the image; without ``in_place`` its
    list's first slot counted from the band's first (``nloc``) goes to ``loc``."""
    p = i * width + j
    if not in_place:
        loc[p] = nloc
    return (i - r0) * width + j, p


@njit(cache=True)
def _slot(in_place, cursor, p, wpos, wend, n, full):
    """Where pixel ``p``'s ``n`` fragments go: at ``cursor[p]``, or next in the thread's
    buffer while it has room (else ``full``). Returns (first slot, next free, full)."""
    if in_place:
        return cursor[p], wpos, full
    if wpos + n > wend:
        return wpos, wpos, True
    return wpos, wpos + n, full


@njit(cache=True)
def _sort_by_depth(g_z, g_t, g_m, n):
    """Sort ``n`` fragments by (centre z, triangle) in place (insertion: lists are short
    and arrive in submission order, which equal depths keep)."""
    for a in range(1, n):
        z, t, mk = g_z[a], g_t[a], g_m[a]
        q = a - 1
        while q >= 0 and (g_z[q] > z or (g_z[q] == z and g_t[q] > t)):
            g_z[q + 1], g_t[q + 1], g_m[q + 1] = g_z[q], g_t[q], g_m[q]
            q -= 1
        g_z[q + 1], g_t[q + 1], g_m[q + 1] = z, t, mk


# --------------------------------------------------------------------------- general band
@njit(cache=True)
def _arrive(t, r0, r1, tab, bbox, offsets, width, opaque, csamp, bcnt, s_tri, s_z, s_mask,
            s_next, head, tail, oz, ot, zs, ns, xy, exact, poly):
    """Step 1 for triangle ``t`` over rows ``r0..r1`` of a band: its fragments, with their
    coverage masks, appended to the band's per-pixel lists, unless hidden at every covered
    sample by a nearer opaque one (step 2); an opaque one becomes the nearest opaque
    fragment ``(oz, ot)`` of the samples it is nearest at.

    ``bcnt`` (band pixels,) counts the fragments with coverage of each pixel; ``csamp`` is
    the sample at the pixel centre (its depth is the fragment's, bitwise), -1 if none. The
    caller makes room for every pixel of the triangle's box first. Returns (entries used,
    samples covered, fragments dropped).

    ``exact`` (``render.coverage: exact``): a triangle that covers part of a pixel but none
    of its samples still gets a fragment there (mask 0, never hidden by the samples: its
    visible area is decided by the compositing); ``xy`` (m, 3, 2) raster corners and
    ``poly`` (4, MAX_VERTICES) scratch for its clipped area.
    """
    E, TL, inva, zc = tab
    S = offsets.shape[0]
    covered = 0
    dropped = 0
    i0 = max(bbox[t, 0], r0)
    i1 = min(bbox[t, 1], r1)
    # the spans follow the samples; exact coverage needs every pixel the triangle touches
    wide = bbox[t, 3] - bbox[t, 2] + 1 >= _SPAN_MIN_WIDTH and not exact
    for i in range(i0, i1 + 1):
        jl, jr = bbox[t, 2], bbox[t, 3]
        if wide:
            # the union over the sample rows of the rasterizer's spans
            ul, ur = jr + 1, jl - 1
            for s in range(S):
                a, b = _columns(E, t, i + offsets[s, 1], offsets[s, 0], jl, jr)
                ul = min(ul, a)
                ur = max(ur, b)
            jl, jr = ul, ur
        for j in range(jl, jr + 1):
            mask = np.uint64(0)
            for s in range(S):
                inside, e0, e1, e2 = covers(E, TL, t, j + offsets[s, 0], i + offsets[s, 1])
                if inside:
                    mask |= np.uint64(1) << np.uint64(s)
                    covered += 1
                    zs[s] = depth_at(zc, inva, t, e0, e1, e2)
            if mask == 0 and not (exact and pixel_area(xy, t, i, j, poly[0], poly[1], poly[2],
                                                       poly[3])[0] > _OVERLAP):
                continue
            lp = (i - r0) * width + j
            bcnt[lp] += 1
            hidden = mask != 0
            for s in range(S):
                if (mask >> np.uint64(s)) & np.uint64(1) and _seen(zs[s], t, oz[lp, s],
                                                                   ot[lp, s]):
                    hidden = False
                    break
            if hidden:
                dropped += 1
                continue
            if opaque:
                for s in range(S):
                    if (mask >> np.uint64(s)) & np.uint64(1):
                        z = zs[s]
                        o = ot[lp, s]
                        # oz is only set where ot is (the band starts with ot = none)
                        if ((o == _NONE and z == z)
                                or (o != _NONE and (z < oz[lp, s] or (z == oz[lp, s] and t < o)))):
                            oz[lp, s] = z
                            ot[lp, s] = t
            s_tri[ns] = t
            if csamp >= 0 and (mask >> np.uint64(csamp)) & np.uint64(1):
                s_z[ns] = zs[csamp]   # the same expression at the same point
            else:
                s_z[ns] = _plane_z(tab, t, j + 0.5, i + 0.5)
            s_mask[ns] = mask
            s_next[ns] = -1
            if head[lp] < 0:
                head[lp] = ns
            else:
                s_next[tail[lp]] = ns
            tail[lp] = ns
            ns += 1
    return ns, covered, dropped


@njit(cache=True)
def _emit(r0, r1, tab, offsets, width, in_place, all_opaque, bcnt, loc, cursor, frag_tri,
          frag_z, frag_mask, ids, s_tri, s_z, s_mask, s_next, head, oz, ot, zs, g_t, g_z,
          g_m, wpos, wend, out):
    """Steps 2 and 3 at the end of a band: per pixel, drop the stored fragments a later,
    nearer opaque one hid; sort the rest by (centre z, triangle) into the lists (at
    ``cursor[p]`` when ``in_place``, else one pixel after the other from ``wpos`` while
    that stays below ``wend``); write the nearest covering fragment of each sample into
    ``ids``.

    Without ``in_place``, ``loc[p]`` gets the first slot of pixel ``p``'s list counted
    from the band's first. ``all_opaque``: the band has no transparent triangle, so the
    nearest covering fragment of a sample is its nearest opaque one (``ot``; none where
    that is at +inf). ``g_t``, ``g_z``, ``g_m`` hold at least as many entries as the band
    stored. ``out`` (6,) int64 gets: fragments built, most built at a pixel, pixels with
    more than one built, fragments kept, most kept at a pixel, samples with a fragment.
    Returns (the number dropped, the next free slot, True if the buffer ran out of room:
    nothing of the band counts as written then)."""
    S = offsets.shape[0]
    late = 0
    full = False
    nloc = max_kept = visible = 0
    # (rows then columns: no integer division per pixel)
    for i in range(r0, r1 + 1):
        for j in range(width):
            lp, p = _list_start(loc, in_place, i, j, r0, width, nloc)
            k = head[lp]
            if k < 0:
                for s in range(S):
                    ids[i, j, s] = -1
                continue
            # the stored fragments still seen at some sample, in submission order
            n = 0
            while k >= 0:
                t = s_tri[k]
                mk = s_mask[k]
                ok = mk == 0    # exact coverage's fragment between the samples
                for s in range(S):
                    if not (mk >> np.uint64(s)) & np.uint64(1):
                        continue
                    o = ot[lp, s]
                    if o == _NONE or o == t or _seen(
                            _plane_z(tab, t, j + offsets[s, 0], i + offsets[s, 1]), t,
                            oz[lp, s], o):
                        ok = True
                        break
                if ok:
                    g_t[n], g_z[n], g_m[n] = t, s_z[k], mk
                    n += 1
                else:
                    late += 1
                k = s_next[k]
            nloc += n
            max_kept = max(max_kept, n)
            _sort_by_depth(g_z, g_t, g_m, n)
            q, wpos, full = _slot(in_place, cursor, p, wpos, wend, n, full)
            if not full:
                for a in range(n):
                    frag_tri[q + a] = g_t[a]
                    frag_z[q + a] = g_z[a]
                    frag_mask[q + a] = g_m[a]
            if all_opaque:
                for s in range(S):
                    b = -1
                    if ot[lp, s] != _NONE and oz[lp, s] < np.inf:
                        b = ot[lp, s]
                    ids[i, j, s] = b
                    visible += b >= 0
                continue
            # the least (z, triangle) among the kept ones, NaN and +inf never taken
            for s in range(S):
                ids[i, j, s] = -1
                zs[s] = np.inf
            for a in range(n):
                t = g_t[a]
                for s in range(S):
                    if (g_m[a] >> np.uint64(s)) & np.uint64(1):
                        z = _plane_z(tab, t, j + offsets[s, 0], i + offsets[s, 1])
                        b = ids[i, j, s]
                        if z < zs[s] or (b >= 0 and z == zs[s] and t < b):
                            zs[s] = z
                            ids[i, j, s] = t
            for s in range(S):
                visible += ids[i, j, s] >= 0
    out[0], out[1], out[2] = nloc, max_kept, visible
    return late, wpos, full


# --------------------------------------------------------------------------- opaque band
@njit(cache=True)
def _arrive_opaque(t, r0, r1, tab, bbox, offsets, width, bcnt, oz, ot, cov, tk):
    """:func:`_arrive` for a band of opaque triangles only, keeping no lists: the nearest
    opaque fragment of each sample and the counters, all that :func:`_emit_opaque` needs.

    ``oz``, ``ot`` (band rows * S * W,) float64 / int32: depth and triangle of the nearest
    opaque fragment of each sample, laid out (row, sample, column), contiguous along the
    inner loop (start at +inf, none); ``bcnt`` (band pixels,) int32; ``cov``, ``tk`` (W,)
    uint8 scratch: per column, covered at some sample, nearest at some sample. Row by row
    and sample by sample, branch-free. Returns (samples covered, fragments dropped on
    arrival, fragments stored, True if a covered sample's depth is NaN: the band must then
    take the general path).
    """
    E, TL, inva, zc = tab
    S = offsets.shape[0]
    WS = width * S
    tt = np.int32(t)
    covered = 0
    stored = 0
    nan = 0
    i0 = max(bbox[t, 0], r0)
    i1 = min(bbox[t, 1], r1)
    j0, j1 = bbox[t, 2], bbox[t, 3]
    wide = j1 - j0 + 1 >= _SPAN_MIN_WIDTH
    built = 0
    for i in range(i0, i1 + 1):
        lp0 = (i - r0) * width
        if S > 1:
            for j in range(j0, j1 + 1):
                cov[j] = 0
                tk[j] = 0
        for s in range(S):
            py = i + offsets[s, 1]
            dxs = offsets[s, 0]
            jl, jr = j0, j1
            if wide:
                jl, jr = _columns(E, t, py, dxs, jl, jr)
            lbase = (i - r0) * WS + s * width
            for j in range(jl, jr + 1):
                ins, e0, e1, e2 = covers(E, TL, t, j + dxs, py)
                z = depth_at(zc, inva, t, e0, e1, e2)
                k = np.uint64(lbase + j)
                old = oz[k]
                o = ot[k]
                # _arrive's hidden test and update in one (t never equals o: a triangle
                # meets a pixel once; NaN is caught below)
                take = ins & ((z < old) | ((z == old) & (tt < o)))
                oz[k] = z if take else old
                ot[k] = tt if take else o
                nan |= ins & (z != z)
                covered += ins
                if S == 1:
                    bcnt[np.uint64(lp0 + j)] += ins
                    stored += take
                else:
                    cov[np.uint64(j)] |= ins
                    tk[np.uint64(j)] |= take
        if S > 1:
            for j in range(j0, j1 + 1):
                c = cov[j]
                bcnt[lp0 + j] += c
                stored += tk[j]
                built += c
    if S == 1:
        built = covered
    # a fragment is dropped on arrival when it covers some sample and is nearest at none
    return covered, built - stored, stored, nan != 0


@njit(cache=True)
def _emit_opaque1(r0, r1, width, in_place, bcnt, loc, cursor, frag_tri, frag_z, frag_mask,
                  ids, oz, ot, wpos, wend, out):
    """:func:`_emit_opaque` for one sample at the pixel centre: a pixel keeps at most one
    fragment, its depth the sample's. ``oz``, ``ot`` (band pixels,): flat. Returns
    (fragments kept, the next free slot, True if the buffer ran out of room)."""
    npb = (r1 - r0 + 1) * width
    p0 = r0 * width
    idf = ids.reshape(-1)
    nloc = visible = 0
    for lp in range(npb):
        p = p0 + lp
        if not in_place:
            loc[p] = nloc
        t = ot[lp]
        kept = t != _NONE
        b = t if kept and oz[lp] < np.inf else -1
        idf[p] = b
        visible += b >= 0
        if kept:
            q = cursor[p] if in_place else wpos + nloc
            if in_place or q < wend:
                frag_tri[q] = t
                frag_z[q] = oz[lp]
                frag_mask[q] = np.uint64(1)
            nloc += 1
    out[0], out[1], out[2] = nloc, 1 if nloc > 0 else 0, visible
    # one fragment per pixel: the buffer holds the band if and only if the last one fits
    return nloc, wpos + nloc, wpos + nloc > wend


@njit(cache=True)
def _emit_opaque(r0, r1, tab, offsets, width, in_place, bcnt, loc, cursor, frag_tri,
                 frag_z, frag_mask, ids, oz, ot, g_t, g_z, g_m, wpos, wend, out):
    """:func:`_emit` for a band :func:`_arrive_opaque` built. With only opaque fragments
    and no NaN depth, a pixel keeps exactly the nearest opaque fragment of each of its
    samples (``ot``; every other one is hidden wherever it covers), so its list is those
    distinct triangles, sorted by (centre z, triangle): the lists :func:`_emit` writes. A
    triangle covers the samples it is nearest at, none of those nothing is nearest at (it
    would be), and the inside test decides the samples another one is nearest at (so a
    pixel inside one triangle needs no test). ``g_t``, ``g_z``, ``g_m`` (at least S,):
    scratch. Returns (fragments kept, the next free slot, True if the buffer ran out of
    room, True if a centre depth is NaN: the band must take the general path then, which
    rewrites all this one wrote). ``oz``, ``ot``: flat, laid out as
    :func:`_arrive_opaque`'s."""
    E, TL, inva, zc = tab
    S = offsets.shape[0]
    WS = width * S
    full = False
    nloc = max_kept = visible = 0
    for i in range(r0, r1 + 1):
        for j in range(width):
            lp, p = _list_start(loc, in_place, i, j, r0, width, nloc)
            n = 0
            owned = np.uint64(0)
            for s in range(S):
                k = (i - r0) * WS + s * width + j
                t = ot[k]
                b = -1
                if t != _NONE:
                    if oz[k] < np.inf:
                        b = t
                    a = 0
                    while a < n and g_t[a] != t:
                        a += 1
                    if a == n:
                        g_t[n] = t
                        g_m[n] = 0
                        n += 1
                    # t covers s (it is the nearest there)
                    g_m[a] |= np.uint64(1) << np.uint64(s)
                    owned |= np.uint64(1) << np.uint64(s)
                ids[i, j, s] = b
                visible += b >= 0
            if n == 0:
                continue
            nloc += n
            max_kept = max(max_kept, n)
            for a in range(n):
                g_z[a] = _plane_z(tab, g_t[a], j + 0.5, i + 0.5)
                if not (g_z[a] == g_z[a]):
                    return nloc, wpos, full, True
            _sort_by_depth(g_z, g_t, g_m, n)
            q, wpos, full = _slot(in_place, cursor, p, wpos, wend, n, full)
            if full:
                continue
            for a in range(n):
                t = g_t[a]
                mk = g_m[a]
                if n > 1:
                    # the samples another triangle is nearest at: covered by t too?
                    for s in range(S):
                        bit = np.uint64(1) << np.uint64(s)
                        if (owned & bit) and not (mk & bit):
                            if covers(E, TL, t, j + offsets[s, 0], i + offsets[s, 1])[0]:
                                mk |= bit
                frag_tri[q + a] = t
                frag_z[q + a] = g_z[a]
                frag_mask[q + a] = mk
    out[0], out[1], out[2] = nloc, max_kept, visible
    return nloc, wpos, full, False


# --------------------------------------------------------------------------- one band
@njit(cache=True)
def _band_counters(band_stats, band, covered, dropped, late, held, bcnt, npb, out):
    """A band's row of :func:`build_lists`'s ``band_stats``: its arrivals' counters, the
    fragments built per pixel (``bcnt``) and the emit's ``out`` (kept, most kept,
    visible)."""
    n_built = max_built = multi = 0
    for lp in range(npb):
        c = bcnt[lp]
        n_built += c
        max_built = max(max_built, c)
        multi += c > 1
    band_stats[band] = np.array([covered, dropped, late, held, n_built, max_built, multi,
                                 out[0], out[1], out[2]], np.int64)


@njit(cache=True)
def _grown(a, ns, cap):
    b = np.empty(cap, a.dtype)
    b[:ns] = a[:ns]
    return b


@njit(cache=True)
def _band(band, tab, bbox, band_ptr, items, offsets, width, height, band_h, tri_opaque,
          in_place, csamp, loc, cursor, frag_tri, frag_z, frag_mask, band_stats, ids, s_tri,
          s_z, s_mask, s_next, head, tail, oz, ot, zs, g_t, g_z, g_m, bcnt, cov, tk, out,
          wpos, wend, xy, exact, poly):
    """One band of :func:`build_lists`, with the thread's scratch arrays (returned, grown
    when a triangle might not fit), then the next free slot and whether the buffer ran out
    of room. A band of opaque triangles only takes :func:`_arrive_opaque` and
    :func:`_emit_opaque` (:func:`_emit_opaque1` for one sample at the pixel centre),
    unless a depth is NaN, or ``exact`` (fragments between the samples, :func:`_arrive`).
    ``cov``, ``tk`` (W,) uint8: their scratch."""
    S = offsets.shape[0]
    r0 = band * band_h
    r1 = min(height, r0 + band_h) - 1
    npb = (r1 - r0 + 1) * width
    all_opaque = True
    for it in range(band_ptr[band], band_ptr[band + 1]):
        all_opaque = all_opaque and tri_opaque[items[it]]
    if all_opaque and not exact:
        # no lists while building: the nearest opaque fragment of each sample is the list
        covered = 0
        dropped = 0
        ns = 0
        nan = False
        bcnt[:npb] = 0
        ot1 = ot.reshape(-1)
        oz1 = oz.reshape(-1)
        ot1[:npb * S] = _NONE
        oz1[:npb * S] = np.inf
        for it in range(band_ptr[band], band_ptr[band + 1]):
            c, d, k, nan = _arrive_opaque(items[it], r0, r1, tab, bbox, offsets, width,
                                          bcnt, oz1, ot1, cov, tk)
            covered += c
            dropped += d
            ns += k
            if nan:
                break
        if not nan:
            if S == 1 and offsets[0, 0] == 0.5 and offsets[0, 1] == 0.5:
                kept, wnext, full = _emit_opaque1(r0, r1, width, in_place, bcnt, loc,
                                                  cursor, frag_tri, frag_z, frag_mask, ids,
                                                  oz1, ot1, wpos, wend, out)
            else:
                kept, wnext, full, nan = _emit_opaque(r0, r1, tab, offsets, width, in_place,
                                                      bcnt, loc, cursor, frag_tri, frag_z,
                                                      frag_mask, ids, oz1, ot1, g_t, g_z,
                                                      g_m, wpos, wend, out)
        if not nan:
            _band_counters(band_stats, band, covered, dropped, ns - kept, ns, bcnt, npb, out)
            return s_tri, s_z, s_mask, s_next, g_t, g_z, g_m, wnext, full
        # a NaN depth: the general path below, from a clean band
    for lp in range(npb):
        # tail and oz are read only where head and ot are set
        head[lp] = -1
        bcnt[lp] = 0
        for s in range(S):
            ot[lp, s] = _NONE
    ns = 0
    covered = 0
    dropped = 0
    for it in range(band_ptr[band], band_ptr[band + 1]):
        t = items[it]
        need = ns + ((min(bbox[t, 1], r1) - max(bbox[t, 0], r0) + 1)
                     * (bbox[t, 3] - bbox[t, 2] + 1))
        if need > s_tri.shape[0]:
            cap = max(2 * s_tri.shape[0], need)
            s_tri, s_z = _grown(s_tri, ns, cap), _grown(s_z, ns, cap)
            s_mask, s_next = _grown(s_mask, ns, cap), _grown(s_next, ns, cap)
        ns, c, d = _arrive(t, r0, r1, tab, bbox, offsets, width, tri_opaque[t], csamp, bcnt,
                           s_tri, s_z, s_mask, s_next, head, tail, oz, ot, zs, ns, xy, exact,
                           poly)
        covered += c
        dropped += d
    if g_t.shape[0] < ns:
        cap = max(ns, 2 * g_t.shape[0])
        g_t, g_z, g_m = _grown(g_t, 0, cap), _grown(g_z, 0, cap), _grown(g_m, 0, cap)
    late, wnext, full = _emit(r0, r1, tab, offsets, width, in_place, all_opaque, bcnt, loc,
                              cursor, frag_tri, frag_z, frag_mask, ids, s_tri, s_z, s_mask,
                              s_next, head, oz, ot, zs, g_t, g_z, g_m, wpos, wend, out)
    _band_counters(band_stats, band, covered, dropped, late, ns, bcnt, npb, out)
    return s_tri, s_z, s_mask, s_next, g_t, g_z, g_m, wnext, full


@njit(cache=True, parallel=True)
def build_lists(tab, bbox, band_ptr, items, offsets, width, height, band_h, nthreads,
                tri_opaque, in_place, bands, loc, cursor, frag_tri, frag_z, frag_mask,
                band_off, band_stats, ids, xy, exact):
    """Build every pixel's list band by band, dropping hidden fragments as they arrive.

    Parameters
    ----------
    tab : tuple
        ``(E, TL, inva, z)``: the raster core's triangle table
        (:func:`renderlab.raster.core.table_of`).
    bbox : (m, 4) int32
        From :func:`sample_boxes`.
    band_ptr : (nbands + 1,) int64
    items : (total,) int32
        Triangles of each band, in submission order (:func:`bin_bands`).
    offsets : (S, 2) float64
    width, height, band_h, nthreads : int
    tri_opaque : (m,) bool
    in_place : bool
        True: write the lists at ``cursor``. False: count (``loc``) and write each band's
        lists, pixel after pixel, into the thread's share of ``frag_*`` (``len //
        nthreads`` slots each; a band that does not fit gets ``band_off`` -1).
    bands : (k,) int64
        The bands to build.
    loc : (H*W,) int64
        Not ``in_place``: out, first slot of each pixel's list counted from its band's
        first.
    cursor : (H*W,) int64
        ``in_place``: first slot of each pixel (``pixel_start[:-1]``).
    frag_tri, frag_z, frag_mask : (n,) int32 / float64 / uint64
        Out.
    band_off : (nbands,) int64
        Not ``in_place``: out, first slot of each band's lists, -1 if they did not fit.
    band_stats : (nbands, 10) int64
        Out: covered samples, fragments dropped on arrival, fragments dropped at the end of
        the band, most fragments held in the band's lists; fragments with coverage (the
        depth complexity's sum), most of them at a pixel, pixels with more than one,
        fragments kept, most kept at a pixel, samples with a fragment.
    ids : (H, W, S) int32
        Out: the nearest covering triangle of each sample, -1 for none.
    xy : (m, 3, 2) float64
        Raster corners (for ``exact``).
    exact : bool
        ``render.coverage: exact``: keep fragments that cover part of a pixel but none of
        its samples (:func:`_arrive`).
    """
    S = offsets.shape[0]
    nb = bands.shape[0]
    share = frag_tri.shape[0] // nthreads
    csamp = -1
    for s in range(S):
        if csamp < 0 and offsets[s, 0] == 0.5 and offsets[s, 1] == 0.5:
            csamp = s
    for th in prange(nthreads):
        cap = 4096
        s_tri = np.empty(cap, np.int32)
        s_z = np.empty(cap)
        s_mask = np.empty(cap, np.uint64)
        s_next = np.empty(cap, np.int64)
        head = np.empty(band_h * width, np.int64)
        tail = np.empty(band_h * width, np.int64)
        oz = np.empty((band_h * width, S))
        ot = np.empty((band_h * width, S), np.int32)
        zs = np.empty(S)
        g_t = np.empty(max(64, S), np.int64)
        g_z = np.empty(max(64, S))
        g_m = np.empty(max(64, S), np.uint64)
        bcnt = np.empty(band_h * width, np.int32)
        cov = np.empty(width, np.uint8)
        tk = np.empty(width, np.uint8)
        out = np.zeros(3, np.int64)
        poly = np.empty((4, MAX_VERTICES))
        wpos = th * share
        wend = wpos + share
        for bi in range(th, nb, nthreads):
            band = bands[bi]
            s_tri, s_z, s_mask, s_next, g_t, g_z, g_m, wnext, full = _band(
                band, tab, bbox, band_ptr, items, offsets, width, height, band_h,
                tri_opaque, in_place, csamp, loc, cursor, frag_tri, frag_z, frag_mask,
                band_stats, ids, s_tri, s_z, s_mask, s_next, head, tail, oz, ot, zs, g_t,
                g_z, g_m, bcnt, cov, tk, out, wpos, wend, xy, exact, poly)
            if not in_place:
                band_off[band] = -1 if full else wpos
                if not full:
                    wpos = wnext


@njit(cache=True, parallel=True)
def gather_bands(band_off, band_base, width, band_h, face, buf_tri, buf_z, buf_mask,
                 pixel_start, frag_tri, frag_face, frag_z, frag_mask):
    """The CSR arrays from the buffered :func:`build_lists`.

    ``pixel_start[p]`` holds the pixel's first slot counted from its band's (``loc``);
    ``band_base[b]`` (nbands + 1,), the prefix sum of the kept fragments per band, is
    added to it for the pixels ``p`` of band ``b`` (the last entry is written too); the
    lists of each band that fitted the buffer (``band_off`` >= 0) are copied to their
    place (a band's pixels are consecutive, so are their lists), with
    ``frag_face = face[frag_tri]``."""
    nbands = band_off.shape[0]
    npix = pixel_start.shape[0] - 1
    pixel_start[npix] = band_base[nbands]
    for band in prange(nbands):
        p0 = min(npix, band * band_h * width)
        p1 = min(npix, p0 + band_h * width)
        base = band_base[band]
        for p in range(p0, p1):
            pixel_start[p] += base
        if band_off[band] < 0:
            continue
        src = band_off[band]
        for k in range(band_base[band + 1] - base):
            t = buf_tri[src + k]
            frag_tri[base + k] = t
            frag_face[base + k] = face[t]
            frag_z[base + k] = buf_z[src + k]
            frag_mask[base + k] = buf_mask[src + k]


# --------------------------------------------------------------------------- driver
def fragment_lists(tab, bbox, offsets, w, h, tri_opaque, face, xy=None, exact=False):
    """Every pixel's list: one pass that counts and writes each band into a buffer of
    twice the pixels (enough for an opaque scene), the bands gathered into place; the
    bands that did not fit are built again straight into place.

    Parameters
    ----------
    tab : tuple
        ``(E, TL, inva, z)`` (:func:`renderlab.raster.core.table_of`).
    bbox : (m, 4) int32
        From :func:`sample_boxes`.
    offsets : (S, 2) float64
    w, h : int
    tri_opaque : (m,) bool
    face : (m,) int32
        Each triangle's face.
    xy : (m, 3, 2) float64, optional
        Raster corners; needed with ``exact``.
    exact : bool
        Keep the fragments between the samples (``render.coverage: exact``; ``bbox``
        must then hold every pixel each triangle touches).

    Returns
    -------
    pixel_start : (H*W + 1,) int64
    frag_tri, frag_face, frag_z, frag_mask : (n,) int32 / int32 / float64 / uint64
    band_stats : (nbands, 10) int64
        :func:`build_lists`'s.
    ids : (H, W, S) int32
        The nearest covering triangle of each sample.
    buffered : int
        Fragments that went through the buffer.
    nthreads : int
        The threads that built them (each held one band's lists at a time).
    """
    nthreads = numba.get_num_threads()
    npix = h * w
    xy = np.zeros((0, 3, 2)) if xy is None else np.ascontiguousarray(xy, np.float64)
    nbands = max(1, -(-h // BAND_H))
    band_ptr, items = bin_bands(bbox, BAND_H, nbands)
    S = len(offsets)
    # the band-local first slots (``loc``) go straight into pixel_start
    start = np.empty(npix + 1, np.int64)
    bs = np.zeros((nbands, 10), np.int64)
    band_off = np.full(nbands, -1, np.int64)
    ids = np.empty((h, w, S), np.int32)
    every = np.arange(nbands, dtype=np.int64)
    size = 2 * npix + 1024 * nthreads
    b_tri = np.empty(size, np.int32)
    b_z = np.empty(size, np.float64)
    b_mask = np.empty(size, np.uint64)
    build_lists(tab, bbox, band_ptr, items, offsets, w, h, BAND_H, nthreads, tri_opaque,
                False, every, start, start, b_tri, b_z, b_mask, band_off, bs, ids, xy, exact)
    base = np.zeros(nbands + 1, np.int64)
    np.cumsum(bs[:, 7], out=base[1:])
    n = int(base[-1])
    buffered = int(bs[band_off >= 0, 7].sum())
    f_tri = np.empty(n, np.int32)
    f_face = np.empty(n, face.dtype)
    f_z = np.empty(n, np.float64)
    f_mask = np.empty(n, np.uint64)
    gather_bands(band_off, base, w, BAND_H, face, b_tri, b_z, b_mask, start, f_tri,
                 f_face, f_z, f_mask)
    del b_tri, b_z, b_mask
    again = np.flatnonzero(band_off < 0).astype(np.int64)
    if len(again):
        build_lists(tab, bbox, band_ptr, items, offsets, w, h, BAND_H, nthreads, tri_opaque,
                    True, again, start, start[:-1], f_tri, f_z, f_mask, band_off, bs, ids, xy,
                    exact)
        for b in again:
            f_face[base[b]:base[b + 1]] = face[f_tri[base[b]:base[b + 1]]]
    return start, f_tri, f_face, f_z, f_mask, bs, ids, buffered, nthreads


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
