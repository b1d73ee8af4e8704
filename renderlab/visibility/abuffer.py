"""The A-buffer method (course section 3), an image-space method.

The course describes the A-buffer as a descendant of the depth buffer in which every pixel
references a *list of surfaces* that contribute to it, each entry holding the surface
identifier, its depth, its opacity, the percent of the pixel's area it covers and a pointer
to the next surface; the pixel's colour is composed from the list over its sub-pixels.

renderlab keeps those lists flat (CSR instead of linked lists, which compiled code walks
faster and which need no allocator):

* ``pixel_start`` (H*W + 1,) int64: pixel ``p = i*W + j`` owns entries
  ``pixel_start[p]:pixel_start[p+1]`` (the course's "pointer to the next surface");
* ``frag_tri`` / ``frag_face``: the screen triangle (``TriangleList`` index) and the
  original face of each fragment (the "surface identifier");
* ``frag_mask`` (uint64): bit ``s`` set where the triangle covers sub-pixel sample ``s``,
  with the depth buffer's own inside test and top-left rule (the "percent of area
  coverage" is ``popcount(mask) / S``, the area-averaged coverage of the stratified grid);
* ``frag_z`` (float64): NDC z of the triangle's plane at the pixel centre (the "depth";
  screen-affine, smaller is nearer); lists are sorted by it, ties in submission order;
* opacity is a per-face table (``opacity=``), not copied into every fragment.

The course's "depth >= 0: a single surface, depth < 0: a list" flag is the list length
here (``stats['pixels_multi']`` counts the pixels with more than one fragment).

Lists are *pruned while they are built* (:func:`build_pruned_lists`), in two compiled
passes over row bands (count, then fill): a fragment is dropped when every sample it covers
already sees a nearer opaque fragment (the A-buffer's hidden-fragment removal; with no
transparency only the visible fragments remain). Each band keeps the nearest opaque
fragment of each of its samples as fragments arrive, drops a hidden fragment on arrival,
and when the band is done drops those that a later, nearer opaque fragment hid, then sorts
each pixel's list; so peak storage is the kept lists plus one band's lists per thread,
following the visible layers rather than the depth complexity. The counters (fragments
built per pixel, list lengths, visible samples) are summed per band in the same pass, and
each band's list offsets are written straight into ``pixel_start`` (no per-pixel count
arrays). A band whose triangles are all opaque keeps no scratch lists at all
(:func:`_arrive_opaque`, :func:`_emit_opaque`): with nothing to see through, a pixel keeps
exactly the nearest opaque fragment of each of its samples, so the band is a depth buffer
(the rasterizer's branch-free loop, ties to the smaller triangle index) and its lists are
read off it, with the counters of the general path (a fragment is dropped on arrival when
it is nearest at none of the samples it covers); a NaN depth sends the band to the
general path. (The unpruned path,
:func:`build_lists`, :func:`sort_lists`, :func:`prune_lists`, :func:`compact_lists`, builds
every fragment first; it gives the same lists and is kept for the tests.) Per-sample
visibility is decided from exact per-sample depths (each fragment's plane evaluated at the
sample with the rasterizer's own expressions), so interpenetrating surfaces are ordered per
sample, not per pixel.

The returned :class:`~renderlab.raster.fragments.FragmentBuffer` holds, per sample, the
*nearest* covering fragment (the front layer; with only opaque surfaces: the visible
surface, identical to the depth buffer's, ties going to the first submitted triangle), and
``lists`` the :class:`~renderlab.raster.fragment_lists.FragmentLists` for compositing
transparent surfaces (the shading stage, :func:`renderlab.shading.composite.composite`).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from renderlab.raster.fragment_lists import FragmentLists, sample_z
from renderlab.raster.fragment_lists import edge_values as _edges
from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import _span, edge_setup
from renderlab.raster.setup import canonical_area2, sample_bbox
from renderlab.raster.triangles import fragments_from_ids, triangle_list
from renderlab.registry import Method

__all__ = ["abuffer", "MAX_SAMPLES", "METHOD"]

#: Sample masks are uint64 bit sets.
MAX_SAMPLES = 64
#: Rows per band: the unit of parallel work (a band owns its pixels, no write races).
_BAND_H = 8
#: Triangles at least this many pixels wide get per-row column spans (a speed-up only).
_SPAN_MIN_WIDTH = 6

# columns of the per-triangle coefficient table
_A0, _B0, _OX0, _OY0 = 0, 1, 2, 3
_Z0, _INVA = 12, 15


# --------------------------------------------------------------------------- kernels
@njit(cache=True, parallel=True)
def triangle_coefficients(xy, z, width, height, offsets, coef, flags, bbox):
    """Edge-function setup of every screen triangle, exactly as the rasterizer's.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners.
    z : (m, 3) float64
        NDC z of the corners.
    width, height : int
    offsets : (S, 2) float64
    coef : (m, 16) float64
        Out: (A, B, ox, oy) of edges v1->v2, v2->v0, v0->v1, then z0, z1, z2, 1/(2 area).
    flags : (m,) int8
        Out: top-left bits 0-2, drawable bit 3.
    bbox : (m, 4) int32
        Out: inclusive pixel rows i0, i1 and columns j0, j1 whose samples may be covered
        (empty, i0 > i1, for undrawable triangles).
    """
    m = xy.shape[0]
    oxmin = offsets[:, 0].min()
    oxmax = offsets[:, 0].max()
    oymin = offsets[:, 1].min()
    oymax = offsets[:, 1].max()
    for t in prange(m):
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        area = canonical_area2(x0, y0, x1, y1, x2, y2)
        for c in range(16):
            coef[t, c] = 0.0
        if area == 0.0 or not (area == area):
            flags[t] = 0
            bbox[t, 0], bbox[t, 1], bbox[t, 2], bbox[t, 3] = 0, -1, 0, -1
            continue
        sign = 1.0 if area > 0.0 else -1.0
        a0, b0, ox0, oy0, t0 = edge_setup(x1, y1, x2, y2, sign)
        a1, b1, ox1, oy1, t1 = edge_setup(x2, y2, x0, y0, sign)
        a2, b2, ox2, oy2, t2 = edge_setup(x0, y0, x1, y1, sign)
        coef[t, 0], coef[t, 1], coef[t, 2], coef[t, 3] = a0, b0, ox0, oy0
        coef[t, 4], coef[t, 5], coef[t, 6], coef[t, 7] = a1, b1, ox1, oy1
        coef[t, 8], coef[t, 9], coef[t, 10], coef[t, 11] = a2, b2, ox2, oy2
        coef[t, 12], coef[t, 13], coef[t, 14] = z[t, 0], z[t, 1], z[t, 2]
        coef[t, 15] = 1.0 / (sign * area)
        flags[t] = np.int8(int(t0) | (int(t1) << 1) | (int(t2) << 2) | 8)
        i0, i1, j0, j1 = sample_bbox(min(x0, min(x1, x2)), max(x0, max(x1, x2)),
                                     min(y0, min(y1, y2)), max(y0, max(y1, y2)),
                                     oxmin, oxmax, oymin, oymax, width, height)
        bbox[t, 0], bbox[t, 1], bbox[t, 2], bbox[t, 3] = i0, i1, j0, j1


@njit(cache=True, inline="always")
def _inside(e0, e1, e2, fl):
    t0 = (fl & 1) != 0
    t1 = (fl & 2) != 0
    t2 = (fl & 4) != 0
    return (((e0 > 0.0) | ((e0 == 0.0) & t0)) & ((e1 > 0.0) | ((e1 == 0.0) & t1))
            & ((e2 > 0.0) | ((e2 == 0.0) & t2)))


@njit(cache=True)
def _bin_bands(bbox, flags, band_h, nbands):
    """Triangles per band of rows, in submission order: (band_ptr (nb+1,), items)."""
    m = bbox.shape[0]
    cnt = np.zeros(nbands + 1, np.int64)
    for t in range(m):
        if flags[t] & 8 and bbox[t, 0] <= bbox[t, 1] and bbox[t, 2] <= bbox[t, 3]:
            for b in range(bbox[t, 0] // band_h, bbox[t, 1] // band_h + 1):
                cnt[b + 1] += 1
    for b in range(nbands):
        cnt[b + 1] += cnt[b]
    pos = cnt[:-1].copy()
    items = np.empty(cnt[nbands], np.int32)
    for t in range(m):
        if flags[t] & 8 and bbox[t, 0] <= bbox[t, 1] and bbox[t, 2] <= bbox[t, 3]:
            for b in range(bbox[t, 0] // band_h, bbox[t, 1] // band_h + 1):
                items[pos[b]] = t
                pos[b] += 1
    return cnt, items


@njit(cache=True, parallel=True)
def build_lists(coef, flags, bbox, band_ptr, items, offsets, width, height, band_h,
                nthreads, fill, counts, cursor, frag_tri, frag_z, frag_mask):
    """One pass over every band: count (``fill`` False) or write (True) the fragments.

    Parameters
    ----------
    coef, flags, bbox : from :func:`triangle_coefficients`
    band_ptr : (nbands + 1,) int64
    items : (total,) int32
        Triangles of each band, in submission order.
    offsets : (S, 2) float64
    width, height, band_h, nthreads : int
    fill : bool
    counts : (H*W,) int64
        Count pass: out, fragments per pixel (zeroed by the caller).
    cursor : (H*W,) int64
        Fill pass: in/out, next free slot of each pixel (starts at ``pixel_start``).
    frag_tri, frag_z, frag_mask : (n,) int32 / float64 / uint64
        Fill pass: out.

    Returns
    -------
    (nbands,) int64
        Covered samples per band (inside tests passed).
    """
    S = offsets.shape[0]
    nbands = band_ptr.shape[0] - 1
    covered_b = np.zeros(nbands, np.int64)
    for th in prange(nthreads):
        for band in range(th, nbands, nthreads):
            r0 = band * band_h
            r1 = min(height, r0 + band_h) - 1
            covered = 0
            for it in range(band_ptr[band], band_ptr[band + 1]):
                t = items[it]
                fl = flags[t]
                i0 = max(bbox[t, 0], r0)
                i1 = min(bbox[t, 1], r1)
                wide = bbox[t, 3] - bbox[t, 2] + 1 >= _SPAN_MIN_WIDTH
                for i in range(i0, i1 + 1):
                    jl, jr = bbox[t, 2], bbox[t, 3]
                    if wide:
                        # union over the sample rows of the rasterizer's own spans
                        ul, ur = jr + 1, jl - 1
                        for s in range(S):
                            py = i + offsets[s, 1]
                            a, b = jl, jr
                            a, b = _span(coef[t, 0] * (py - coef[t, 3]), coef[t, 0],
                                         coef[t, 1], coef[t, 2], offsets[s, 0], a, b)
                            a, b = _span(coef[t, 4] * (py - coef[t, 7]), coef[t, 4],
                                         coef[t, 5], coef[t, 6], offsets[s, 0], a, b)
                            a, b = _span(coef[t, 8] * (py - coef[t, 11]), coef[t, 8],
                                         coef[t, 9], coef[t, 10], offsets[s, 0], a, b)
                            ul = min(ul, a)
                            ur = max(ur, b)
                        jl, jr = ul, ur
                    for j in range(jl, jr + 1):
                        mask = np.uint64(0)
                        for s in range(S):
                            e0, e1, e2 = _edges(coef, t, j + offsets[s, 0],
                                                i + offsets[s, 1])
                            if _inside(e0, e1, e2, fl):
                                mask |= np.uint64(1) << np.uint64(s)
                                covered += 1
                        if mask == 0:
                            continue
                        p = i * width + j
                        if fill:
                            q = cursor[p]
                            frag_tri[q] = t
                            frag_z[q] = sample_z(coef, t, j + 0.5, i + 0.5)
                            frag_mask[q] = mask
                            cursor[p] = q + 1
                        else:
                            counts[p] += 1
            covered_b[band] = covered
    return covered_b


@njit(cache=True, parallel=True)
def sort_lists(pixel_start, frag_tri, frag_z, frag_mask):
    """Sort every pixel's list by (z, triangle index), in place (insertion sort: lists
    are short and filled in submission order, so equal depths keep submission order)."""
    npix = pixel_start.shape[0] - 1
    for p in prange(npix):
        a = pixel_start[p]
        b = pixel_start[p + 1]
        for k in range(a + 1, b):
            z = frag_z[k]
            t = frag_tri[k]
            mk = frag_mask[k]
            q = k - 1
            while q >= a and (frag_z[q] > z or (frag_z[q] == z and frag_tri[q] > t)):
                frag_z[q + 1] = frag_z[q]
                frag_tri[q + 1] = frag_tri[q]
                frag_mask[q + 1] = frag_mask[q]
                q -= 1
            frag_z[q + 1] = z
            frag_tri[q + 1] = t
            frag_mask[q + 1] = mk


@njit(cache=True, parallel=True)
def prune_lists(pixel_start, frag_tri, frag_mask, coef, tri_opaque, offsets, width, keep):
    """Mark the fragments that some covered sample sees before any opaque fragment.

    Parameters
    ----------
    pixel_start : (H*W + 1,) int64
    frag_tri : (n,) int32
    frag_mask : (n,) uint64
    coef : (m, 16) float64
    tri_opaque : (m,) bool
    offsets : (S, 2) float64
    width : int
    keep : (n,) bool
        Out: True where the fragment is in front of (or is) the nearest opaque fragment of
        at least one of its samples, per-sample depth order (z, then triangle index).

    Returns
    -------
    (H*W,) int64
        Kept fragments per pixel.
    """
    S = offsets.shape[0]
    npix = pixel_start.shape[0] - 1
    kept = np.zeros(npix, np.int64)
    for p in prange(npix):
        i = p // width
        j = p - i * width
        a = pixel_start[p]
        b = pixel_start[p + 1]
        oz = np.full(S, np.inf)
        ot = np.full(S, 2147483647, np.int64)
        for k in range(a, b):
            t = frag_tri[k]
            if not tri_opaque[t]:
                continue
            mk = frag_mask[k]
            for s in range(S):
                if (mk >> np.uint64(s)) & np.uint64(1):
                    z = sample_z(coef, t, j + offsets[s, 0], i + offsets[s, 1])
                    if z < oz[s] or (z == oz[s] and t < ot[s]):
                        oz[s] = z
                        ot[s] = t
        n = 0
        for k in range(a, b):
            t = frag_tri[k]
            mk = frag_mask[k]
            ok = False
            for s in range(S):
                if (mk >> np.uint64(s)) & np.uint64(1):
                    if ot[s] == 2147483647:
                        ok = True
                        break
                    z = sample_z(coef, t, j + offsets[s, 0], i + offsets[s, 1])
                    if z < oz[s] or (z == oz[s] and t <= ot[s]) or not (z == z):
                        ok = True
                        break
            keep[k] = ok
            n += ok
        kept[p] = n
    return kept


@njit(cache=True, parallel=True)
def compact_lists(pixel_start, new_start, keep, frag_tri, frag_z, frag_mask, out_tri,
                  out_z, out_mask):
    """Copy the kept fragments of every pixel into the new CSR arrays (order kept)."""
    npix = pixel_start.shape[0] - 1
    for p in prange(npix):
        q = new_start[p]
        for k in range(pixel_start[p], pixel_start[p + 1]):
            if keep[k]:
                out_tri[q] = frag_tri[k]
                out_z[q] = frag_z[k]
                out_mask[q] = frag_mask[k]
                q += 1


@njit(cache=True)
def _arrive(t, r0, r1, coef, flags, bbox, offsets, width, opaque, csamp, bcnt, s_tri, s_z,
            s_mask, s_next, head, tail, oz, ot, zs, ns):
    """Rasterize triangle ``t`` over rows ``r0..r1`` of a band into its scratch lists,
    dropping each fragment hidden at every covered sample by a nearer opaque one.

    ``bcnt`` (band pixels,) counts the fragments with coverage of each pixel of the band;
    ``csamp`` is the sample at the pixel centre (its depth is the list's centre depth,
    bitwise), -1 if none. Returns (entries used, samples covered, fragments dropped). The
    caller makes room for every pixel of the triangle's box first (arrays are not grown
    here, so the loops compile tight).
    """
    S = offsets.shape[0]
    none = 2147483647
    fl = flags[t]
    # the coefficients in locals: the stores into the scratch lists below could alias
    # ``coef``, which would reload them per sample
    a0, b0, ox0, oy0 = coef[t, 0], coef[t, 1], coef[t, 2], coef[t, 3]
    a1, b1, ox1, oy1 = coef[t, 4], coef[t, 5], coef[t, 6], coef[t, 7]
    a2, b2, ox2, oy2 = coef[t, 8], coef[t, 9], coef[t, 10], coef[t, 11]
    z0, z1, z2, inva = coef[t, 12], coef[t, 13], coef[t, 14], coef[t, 15]
    covered = 0
    dropped = 0
    i0 = max(bbox[t, 0], r0)
    i1 = min(bbox[t, 1], r1)
    wide = bbox[t, 3] - bbox[t, 2] + 1 >= _SPAN_MIN_WIDTH
    for i in range(i0, i1 + 1):
        jl, jr = bbox[t, 2], bbox[t, 3]
        if wide:
            # union over the sample rows of the rasterizer's own spans
            ul, ur = jr + 1, jl - 1
            for s in range(S):
                py = i + offsets[s, 1]
                a, b = jl, jr
                a, b = _span(a0 * (py - oy0), a0, b0, ox0, offsets[s, 0], a, b)
                a, b = _span(a1 * (py - oy1), a1, b1, ox1, offsets[s, 0], a, b)
                a, b = _span(a2 * (py - oy2), a2, b2, ox2, offsets[s, 0], a, b)
                ul = min(ul, a)
                ur = max(ur, b)
            jl, jr = ul, ur
        for j in range(jl, jr + 1):
            mask = np.uint64(0)
            for s in range(S):
                # edge_values and sample_z, the same expressions (bitwise the same)
                px = j + offsets[s, 0]
                py = i + offsets[s, 1]
                e0 = a0 * (py - oy0) - b0 * (px - ox0)
                e1 = a1 * (py - oy1) - b1 * (px - ox1)
                e2 = a2 * (py - oy2) - b2 * (px - ox2)
                if _inside(e0, e1, e2, fl):
                    mask |= np.uint64(1) << np.uint64(s)
                    covered += 1
                    zs[s] = (e0 * z0 + e1 * z1 + e2 * z2) * inva
            if mask == 0:
                continue
            lp = (i - r0) * width + j
            bcnt[lp] += 1
            # hidden at every covered sample by a nearer opaque fragment?
            hidden = True
            for s in range(S):
                if (mask >> np.uint64(s)) & np.uint64(1):
                    z = zs[s]
                    o = ot[lp, s]
                    if (o == none or z < oz[lp, s] or (z == oz[lp, s] and t <= o)
                            or not (z == z)):
                        hidden = False
                        if not opaque:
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
                        if ((o == none and z == z)
                                or (o != none and (z < oz[lp, s] or (z == oz[lp, s] and t < o)))):
                            oz[lp, s] = z
                            ot[lp, s] = t
            s_tri[ns] = t
            if csamp >= 0 and (mask >> np.uint64(csamp)) & np.uint64(1):
                s_z[ns] = zs[csamp]   # the same expression at the same point
            else:
                s_z[ns] = sample_z(coef, t, j + 0.5, i + 0.5)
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
def _emit(r0, r1, coef, offsets, width, mode, all_opaque, bcnt, loc, cursor, frag_tri,
          frag_z, frag_mask, ids, s_tri, s_z, s_mask, s_next, head, oz, ot, zs, g_k, wpos,
          wend, out):
    """The end of a band: per pixel, drop the stored fragments a later, nearer opaque one
    hid; sort the rest by (centre z, triangle) into the lists, at ``cursor[p]`` (mode 1)
    or one pixel after the other from ``wpos`` while that stays below ``wend`` (mode 2),
    and write the nearest covering fragment of each sample into ``ids`` (modes 1, 2).

    Modes 0, 2 write ``loc[p]``, the first slot of pixel ``p``'s list counted from the
    band's first. ``all_opaque``: the band has no transparent triangle, so the nearest
    covering fragment of a sample is its nearest opaque one (``ot``; none where that is
    at +inf, as :func:`nearest_ids`). ``g_k`` holds at least as many entries as the band
    stored. ``out`` (6,) int64 gets: fragments built, most built at a pixel, pixels with
    more than one built, fragments kept, most kept at a pixel, samples with a fragment.
    Returns (the number dropped, the next free slot, True if mode 2 ran out of room:
    nothing of the band counts as written then)."""
    S = offsets.shape[0]
    none = 2147483647
    late = 0
    full = False
    nloc = 0
    n_built = 0
    max_built = 0
    multi = 0
    max_kept = 0
    visible = 0
    # (rows then columns: no integer division per pixel)
    for i in range(r0, r1 + 1):
        for j in range(width):
            lp = (i - r0) * width + j
            p = i * width + j
            c = bcnt[lp]
            n_built += c
            max_built = max(max_built, c)
            multi += c > 1
            if mode != 1:
                loc[p] = nloc
            k = head[lp]
            if k < 0:
                # nothing stored at this pixel
                if mode != 0:
                    for s in range(S):
                        ids[i, j, s] = -1
                continue
            # the stored fragments still seen at some sample, in submission order
            n = 0
            while k >= 0:
                t = s_tri[k]
                mk = s_mask[k]
                ok = False
                for s in range(S):
                    if (mk >> np.uint64(s)) & np.uint64(1):
                        if ot[lp, s] == none or ot[lp, s] == t:
                            # no opaque fragment at s, or this is the nearest one
                            ok = True
                            break
                        z = sample_z(coef, t, j + offsets[s, 0], i + offsets[s, 1])
                        if z < oz[lp, s] or (z == oz[lp, s] and t <= ot[lp, s]) or not (z == z):
                            ok = True
                            break
                if ok:
                    g_k[n] = k
                    n += 1
                else:
                    late += 1
                k = s_next[k]
            nloc += n
            max_kept = max(max_kept, n)
            if mode == 0:
                continue
            # sort by (centre z, triangle), as sort_lists (insertion, same input order)
            for a in range(1, n):
                ka = g_k[a]
                z = s_z[ka]
                t = s_tri[ka]
                q = a - 1
                while q >= 0 and (s_z[g_k[q]] > z or (s_z[g_k[q]] == z and s_tri[g_k[q]] > t)):
                    g_k[q + 1] = g_k[q]
                    q -= 1
                g_k[q + 1] = ka
            if mode == 1:
                q = cursor[p]
            else:
                q = wpos
                if wpos + n > wend:
                    full = True
                else:
                    wpos += n
            if mode == 1 or not full:
                for a in range(n):
                    ka = g_k[a]
                    frag_tri[q + a] = s_tri[ka]
                    frag_z[q + a] = s_z[ka]
                    frag_mask[q + a] = s_mask[ka]
            # the nearest covering fragment of each sample, as nearest_ids: the least
            # (z, triangle) among the kept ones, NaN and +inf never taken
            if all_opaque:
                for s in range(S):
                    b = -1
                    if ot[lp, s] != none and oz[lp, s] < np.inf:
                        b = ot[lp, s]
                    ids[i, j, s] = b
                    visible += b >= 0
                continue
            for s in range(S):
                ids[i, j, s] = -1
                zs[s] = np.inf
            for a in range(n):
                ka = g_k[a]
                t = s_tri[ka]
                mk = s_mask[ka]
                for s in range(S):
                    if (mk >> np.uint64(s)) & np.uint64(1):
                        z = sample_z(coef, t, j + offsets[s, 0], i + offsets[s, 1])
                        b = ids[i, j, s]
                        if z < zs[s] or (b >= 0 and z == zs[s] and t < b):
                            zs[s] = z
                            ids[i, j, s] = t
            for s in range(S):
                visible += ids[i, j, s] >= 0
    out[0] = n_built
    out[1] = max_built
    out[2] = multi
    out[3] = nloc
    out[4] = max_kept
    out[5] = visible
    return late, wpos, full


@njit(cache=True)
def _arrive_opaque(t, r0, r1, coef, flags, bbox, offsets, width, bcnt, oz, ot, cov, tk):
    """:func:`_arrive` for a band of opaque triangles only, keeping no scratch lists: the
    nearest opaque fragment of each sample and the counters, all that :func:`_emit_opaque`
    needs.

    ``oz``, ``ot`` (band rows * S * W,) float64 / int32: depth and triangle of the nearest
    opaque fragment of each sample, laid out (row, sample, column) as the depth buffer's
    (start at +inf, none); ``bcnt`` (band pixels,) int32; ``cov``, ``tk`` (W,) uint8
    scratch: per column, covered at some sample, nearest at some sample. Row by row and
    sample by sample, branch-free: the depth buffer's loop with :func:`_arrive`'s tests.
    Returns (samples covered, fragments dropped on arrival, fragments stored, True if a
    covered sample's depth is NaN: the band must then take the general path, which this
    one does not reproduce there).
    """
    S = offsets.shape[0]
    WS = width * S
    fl = flags[t]
    t0 = (fl & 1) != 0
    t1 = (fl & 2) != 0
    t2 = (fl & 4) != 0
    tt = np.int32(t)
    a0, b0, ox0, oy0 = coef[t, 0], coef[t, 1], coef[t, 2], coef[t, 3]
    a1, b1, ox1, oy1 = coef[t, 4], coef[t, 5], coef[t, 6], coef[t, 7]
    a2, b2, ox2, oy2 = coef[t, 8], coef[t, 9], coef[t, 10], coef[t, 11]
    z0, z1, z2, inva = coef[t, 12], coef[t, 13], coef[t, 14], coef[t, 15]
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
            # the expressions of _arrive (edge_values, sample_z), bitwise the same
            py = i + offsets[s, 1]
            dxs = offsets[s, 0]
            e0r = a0 * (py - oy0)
            e1r = a1 * (py - oy1)
            e2r = a2 * (py - oy2)
            jl, jr = j0, j1
            if wide:
                jl, jr = _span(e0r, a0, b0, ox0, dxs, jl, jr)
                jl, jr = _span(e1r, a1, b1, ox1, dxs, jl, jr)
                jl, jr = _span(e2r, a2, b2, ox2, dxs, jl, jr)
            lbase = (i - r0) * WS + s * width
            for j in range(jl, jr + 1):
                px = j + dxs
                e0 = e0r - b0 * (px - ox0)
                e1 = e1r - b1 * (px - ox1)
                e2 = e2r - b2 * (px - ox2)
                ins = (((e0 > 0.0) | ((e0 == 0.0) & t0))
                       & ((e1 > 0.0) | ((e1 == 0.0) & t1))
                       & ((e2 > 0.0) | ((e2 == 0.0) & t2)))
                z = (e0 * z0 + e1 * z1 + e2 * z2) * inva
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
def _emit_opaque1(r0, r1, width, mode, bcnt, loc, cursor, frag_tri, frag_z, frag_mask, ids,
                  oz, ot, wpos, wend, out):
    """:func:`_emit_opaque` for one sample at the pixel centre: a pixel keeps at most one
    fragment, its depth the sample's. ``oz``, ``ot`` (band pixels,): flat. Returns
    (fragments kept, the next free slot, True if mode 2 ran out of room)."""
    none = 2147483647
    npb = (r1 - r0 + 1) * width
    p0 = r0 * width
    idf = ids.reshape(-1)
    nloc = 0
    n_built = 0
    max_built = 0
    multi = 0
    visible = 0
    for lp in range(npb):
        p = p0 + lp
        c = bcnt[lp]
        n_built += c
        max_built = max(max_built, c)
        multi += c > 1
        if mode != 1:
            loc[p] = nloc
        t = ot[lp]
        kept = t != none
        b = t if kept and oz[lp] < np.inf else -1
        if mode != 0:
            idf[p] = b
        visible += b >= 0
        if kept:
            q = cursor[p] if mode == 1 else wpos + nloc
            if mode == 1 or q < wend:
                frag_tri[q] = t
                frag_z[q] = oz[lp]
                frag_mask[q] = np.uint64(1)
            nloc += 1
    out[0] = n_built
    out[1] = max_built
    out[2] = multi
    out[3] = nloc
    out[4] = 1 if nloc > 0 else 0
    out[5] = visible
    # one fragment per pixel: mode 2 fits if and only if the last one did
    return nloc, wpos + nloc, wpos + nloc > wend


@njit(cache=True)
def _emit_opaque(r0, r1, coef, flags, offsets, width, mode, bcnt, loc, cursor, frag_tri,
                 frag_z, frag_mask, ids, oz, ot, g_t, g_z, g_m, wpos, wend, out):
    """:func:`_emit` for a band :func:`_arrive_opaque` built. With only opaque fragments
    and no NaN depth, a pixel keeps exactly the nearest opaque fragment of each of its
    samples (``ot``; every other stored one is hidden wherever it covers), so its list is
    those distinct triangles, sorted by (centre z, triangle) with their centre depths from
    :func:`sample_z`: the lists :func:`_emit` writes. A triangle covers the samples it is
    nearest at, none of those nothing is nearest at (it would be), and the inside test
    decides the samples another one is nearest at (so a pixel inside one triangle needs
    no test). ``g_t``, ``g_z``, ``g_m`` (at least S,) int64 / float64 / uint64: scratch.
    Returns (fragments kept, the next free slot, True if mode 2 ran out of room, True if
    a centre depth is NaN: the band must take the general path then, which rewrites all
    this one wrote). ``oz``, ``ot``: flat, laid out as :func:`_arrive_opaque`'s."""
    S = offsets.shape[0]
    WS = width * S
    none = 2147483647
    full = False
    nloc = 0
    n_built = 0
    max_built = 0
    multi = 0
    max_kept = 0
    visible = 0
    for i in range(r0, r1 + 1):
        for j in range(width):
            lp = (i - r0) * width + j
            p = i * width + j
            c = bcnt[lp]
            n_built += c
            max_built = max(max_built, c)
            multi += c > 1
            if mode != 1:
                loc[p] = nloc
            n = 0
            owned = np.uint64(0)
            for s in range(S):
                k = (i - r0) * WS + s * width + j
                t = ot[k]
                b = -1
                if t != none:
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
                if mode != 0:
                    ids[i, j, s] = b
                visible += b >= 0
            if n == 0:
                continue
            nloc += n
            max_kept = max(max_kept, n)
            if mode == 0:
                continue
            if mode == 1:
                q = cursor[p]
            else:
                q = wpos
                if wpos + n > wend:
                    full = True
                else:
                    wpos += n
            for a in range(n):
                t = g_t[a]
                z = sample_z(coef, t, j + 0.5, i + 0.5)
                if not (z == z):
                    return nloc, wpos, full, True
                mk = g_m[a]
                q2 = a - 1
                while q2 >= 0 and (g_z[q2] > z or (g_z[q2] == z and g_t[q2] > t)):
                    g_z[q2 + 1] = g_z[q2]
                    g_t[q2 + 1] = g_t[q2]
                    g_m[q2 + 1] = g_m[q2]
                    q2 -= 1
                g_z[q2 + 1] = z
                g_t[q2 + 1] = t
                g_m[q2 + 1] = mk
            if full:
                continue
            for a in range(n):
                t = g_t[a]
                mk = g_m[a]
                if n > 1:
                    # the samples another triangle is nearest at: covered by t too?
                    fl = flags[t]
                    for s in range(S):
                        bit = np.uint64(1) << np.uint64(s)
                        if (owned & bit) and not (mk & bit):
                            e0, e1, e2 = _edges(coef, t, j + offsets[s, 0],
                                                i + offsets[s, 1])
                            if _inside(e0, e1, e2, fl):
                                mk |= bit
                frag_tri[q + a] = t
                frag_z[q + a] = g_z[a]
                frag_mask[q + a] = mk
    out[0] = n_built
    out[1] = max_built
    out[2] = multi
    out[3] = nloc
    out[4] = max_kept
    out[5] = visible
    return nloc, wpos, full, False


@njit(cache=True)
def _pruned_band(band, coef, flags, bbox, band_ptr, items, offsets, width, height, band_h,
                 tri_opaque, mode, csamp, loc, cursor, frag_tri, frag_z, frag_mask,
                 band_stats, ids, s_tri, s_z, s_mask, s_next, head, tail, oz, ot, zs, g_k,
                 bcnt, cov, tk, g_m, out, wpos, wend):
    """One band of :func:`build_pruned_lists` (``mode`` of :func:`_emit`), with the
    thread's scratch arrays (returned, grown when a triangle might not fit), then the next
    free slot and whether mode 2 ran out of room. A band of opaque triangles only takes
    :func:`_arrive_opaque` and :func:`_emit_opaque` (``_emit_opaque1`` for one sample at
    the pixel centre), unless a depth is NaN. ``cov``, ``tk`` (W,) uint8 and ``g_m``
    (S,) uint64: their scratch."""
    S = offsets.shape[0]
    none = 2147483647
    r0 = band * band_h
    r1 = min(height, r0 + band_h) - 1
    npb = (r1 - r0 + 1) * width
    all_opaque = True
    for it in range(band_ptr[band], band_ptr[band + 1]):
        all_opaque = all_opaque and tri_opaque[items[it]]
    if all_opaque:
        # no scratch lists: the nearest opaque fragment of each sample is the list
        covered = 0
        dropped = 0
        ns = 0
        nan = False
        bcnt[:npb] = 0
        ot1 = ot.reshape(-1)
        oz1 = oz.reshape(-1)
        ot1[:npb * S] = none
        oz1[:npb * S] = np.inf
        for it in range(band_ptr[band], band_ptr[band + 1]):
            c, d, k, nan = _arrive_opaque(items[it], r0, r1, coef, flags, bbox, offsets,
                                          width, bcnt, oz1, ot1, cov, tk)
            covered += c
            dropped += d
            ns += k
            if nan:
                break
        if not nan:
            if S == 1 and offsets[0, 0] == 0.5 and offsets[0, 1] == 0.5:
                kept, wnext, full = _emit_opaque1(r0, r1, width, mode, bcnt, loc, cursor,
                                                  frag_tri, frag_z, frag_mask, ids, oz1,
                                                  ot1, wpos, wend, out)
            else:
                kept, wnext, full, nan = _emit_opaque(r0, r1, coef, flags, offsets, width,
                                                      mode, bcnt, loc, cursor, frag_tri,
                                                      frag_z, frag_mask, ids, oz1, ot1, g_k,
                                                      zs, g_m, wpos, wend, out)
        if not nan:
            band_stats[band, 0] = covered
            band_stats[band, 1] = dropped
            band_stats[band, 2] = ns - kept
            band_stats[band, 3] = ns
            for c in range(6):
                band_stats[band, 4 + c] = out[c]
            return s_tri, s_z, s_mask, s_next, g_k, wnext, full
        # a NaN depth: the general path below, from a clean band
    for lp in range(npb):
        # tail and oz are read only where head and ot are set
        head[lp] = -1
        bcnt[lp] = 0
        for s in range(S):
            ot[lp, s] = none
    ns = 0
    covered = 0
    dropped = 0
    for it in range(band_ptr[band], band_ptr[band + 1]):
        t = items[it]
        need = ns + ((min(bbox[t, 1], r1) - max(bbox[t, 0], r0) + 1)
                     * (bbox[t, 3] - bbox[t, 2] + 1))
        if need > s_tri.shape[0]:
            cap = max(2 * s_tri.shape[0], need)
            a1 = np.empty(cap, np.int32)
            a1[:ns] = s_tri[:ns]
            s_tri = a1
            a2 = np.empty(cap)
            a2[:ns] = s_z[:ns]
            s_z = a2
            a3 = np.empty(cap, np.uint64)
            a3[:ns] = s_mask[:ns]
            s_mask = a3
            a4 = np.empty(cap, np.int64)
            a4[:ns] = s_next[:ns]
            s_next = a4
        op = tri_opaque[t]
        ns, c, d = _arrive(t, r0, r1, coef, flags, bbox, offsets, width, op, csamp, bcnt,
                           s_tri, s_z, s_mask, s_next, head, tail, oz, ot, zs, ns)
        covered += c
        dropped += d
    if g_k.shape[0] < ns:
        g_k = np.empty(max(ns, 2 * g_k.shape[0]), np.int64)
    late, wnext, full = _emit(r0, r1, coef, offsets, width, mode, all_opaque, bcnt, loc,
                              cursor, frag_tri, frag_z, frag_mask, ids, s_tri, s_z, s_mask,
                              s_next, head, oz, ot, zs, g_k, wpos, wend, out)
    band_stats[band, 0] = covered
    band_stats[band, 1] = dropped
    band_stats[band, 2] = late
    band_stats[band, 3] = ns
    for c in range(6):
        band_stats[band, 4 + c] = out[c]
    return s_tri, s_z, s_mask, s_next, g_k, wnext, full


@njit(cache=True, parallel=True)
def build_pruned_lists(coef, flags, bbox, band_ptr, items, offsets, width, height, band_h,
                       nthreads, tri_opaque, mode, bands, loc, cursor, frag_tri,
                       frag_z, frag_mask, band_off, band_stats, ids):
    """Build every pixel's list band by band, dropping hidden fragments as they arrive.

    A band's fragments go to a scratch list per pixel (the course's "pointer to the next
    surface"), with the nearest opaque fragment seen so far at each sample (z, then
    triangle index). A fragment whose every covered sample already sees a nearer opaque
    one (or an equal-depth one of a smaller index) is dropped on arrival, never stored;
    when the band is done, the fragments stored before a nearer opaque one arrived are
    dropped by the same test against the band's final nearest opaque fragments, and the
    rest are sorted by (centre z, triangle index) into the output. The kept set is
    :func:`prune_lists`'s (a dropped fragment is never the nearest opaque one at any of
    its samples), so the lists equal those of :func:`build_lists` + :func:`sort_lists` +
    :func:`prune_lists` + :func:`compact_lists`, while only one band per thread is ever
    held unpruned. A band of opaque triangles only stores no fragment: its nearest opaque
    fragments are its lists (:func:`_arrive_opaque`, :func:`_emit_opaque`).

    Parameters
    ----------
    coef, flags, bbox : from :func:`triangle_coefficients`
    band_ptr : (nbands + 1,) int64
    items : (total,) int32
        Triangles of each band, in submission order.
    offsets : (S, 2) float64
    width, height, band_h, nthreads : int
    tri_opaque : (m,) bool
    mode : int
        2: count (``loc``) and write each band's lists, pixel after pixel, into the
        thread's share of ``frag_*`` (``len // nthreads`` slots each; a band that does not
        fit gets ``band_off`` -1); 1: write the lists at ``cursor``; 0: count only.
    bands : (k,) int64
        The bands to build.
    loc : (H*W,) int64
        Modes 0, 2: out, first slot of each pixel's list counted from its band's first
        (the band's own prefix sum of the kept fragments per pixel).
    cursor : (H*W,) int64
        Mode 1: first slot of each pixel (``pixel_start[:-1]``).
    frag_tri, frag_z, frag_mask : (n,) int32 / float64 / uint64
        Modes 1, 2: out.
    band_off : (nbands,) int64
        Mode 2: out, first slot of each band's lists, -1 if they did not fit.
    band_stats : (nbands, 10) int64
        Out: covered samples, fragments dropped on arrival, fragments dropped at the end of
        the band, most fragments held in the band's scratch lists; fragments with coverage
        (the depth complexity's sum), most of them at a pixel, pixels with more than one,
        fragments kept, most kept at a pixel, samples with a fragment (modes 1, 2).
    ids : (H, W, S) int32
        Modes 1, 2: out, :func:`nearest_ids` of the lists.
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
        g_k = np.empty(64, np.int64)
        bcnt = np.empty(band_h * width, np.int32)
        cov = np.empty(width, np.uint8)
        tk = np.empty(width, np.uint8)
        g_m = np.empty(S, np.uint64)
        out = np.zeros(6, np.int64)
        wpos = th * share
        wend = wpos + share
        for bi in range(th, nb, nthreads):
            band = bands[bi]
            s_tri, s_z, s_mask, s_next, g_k, wnext, full = _pruned_band(
                band, coef, flags, bbox, band_ptr, items, offsets, width, height, band_h,
                tri_opaque, mode, csamp, loc, cursor, frag_tri, frag_z, frag_mask,
                band_stats, ids, s_tri, s_z, s_mask, s_next, head, tail, oz, ot, zs, g_k,
                bcnt, cov, tk, g_m, out, wpos, wend)
            if mode == 2:
                band_off[band] = -1 if full else wpos
                if not full:
                    wpos = wnext


@njit(cache=True, parallel=True)
def gather_bands(band_off, band_base, width, band_h, face, buf_tri, buf_z, buf_mask,
                 pixel_start, frag_tri, frag_face, frag_z, frag_mask):
    """The CSR arrays from mode 2 of :func:`build_pruned_lists`.

    ``pixel_start[p]`` holds the pixel's first slot counted from its band's (``loc``);
    ``band_base[b]`` (nbands + 1,), the prefix sum of the kept fragments per band, is
    added to it for the pixels ``p`` of band ``b`` (the last entry is written too); the
    lists of each band written by mode 2 (``band_off`` >= 0)
    are copied to their place (a band's pixels are consecutive, so are their lists), with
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


@njit(cache=True, parallel=True)
def nearest_ids(pixel_start, frag_tri, frag_mask, coef, offsets, width, height, ids):
    """Per sample, the nearest covering fragment's triangle (the depth buffer's answer).

    Parameters
    ----------
    ids : (H, W, S) int32
        Out: ``TriangleList`` index of the nearest covering triangle (smallest NDC z at
        the sample, ties to the smaller index = first submitted), -1 for none.
    """
    S = offsets.shape[0]
    for i in prange(height):
        bz = np.empty(S)
        for j in range(width):
            p = i * width + j
            for s in range(S):
                ids[i, j, s] = -1
                bz[s] = np.inf
            for k in range(pixel_start[p], pixel_start[p + 1]):
                t = frag_tri[k]
                mk = frag_mask[k]
                for s in range(S):
                    if (mk >> np.uint64(s)) & np.uint64(1):
                        z = sample_z(coef, t, j + offsets[s, 0], i + offsets[s, 1])
                        b = ids[i, j, s]
                        if b < 0:
                            if z < bz[s]:  # as the depth buffer: NaN never wins
                                bz[s] = z
                                ids[i, j, s] = t
                        elif z < bz[s] or (z == bz[s] and t < b):
                            bz[s] = z
                            ids[i, j, s] = t


# --------------------------------------------------------------------------- driver
def abuffer(geometry, camera, front_mask=None, samples: int = 1, opacity=None
            ) -> FragmentBuffer:
    """Render visibility with an A-buffer: per-pixel fragment lists with coverage masks.

    Parameters
    ----------
    geometry : Geometry
        World-space mesh: ``vertices`` (nv, 3), ``faces`` (nf, 3).
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces to keep (back-face culling done by the caller); None keeps every face.
    samples : int
        Samples per pixel (``raster.samples.SUPPORTED_SAMPLES``, at most 64).
    opacity : (nf,) float or None
        Opacity of each face (``MaterialTable.opacity[geometry.face_material]``); faces
        with opacity >= 1 are opaque and hide what lies behind them. None: all opaque.

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2): the nearest
        fragment of each sample (with only opaque faces, the depth buffer's result).
        ``lists``: the :class:`~renderlab.raster.fragment_lists.FragmentLists`. ``stats``
        (besides the setup counters): method, fragments_built (all (triangle, pixel) pairs
        with coverage; their mean per pixel is the depth complexity), fragments (kept after removing fragments hidden
        by opaque ones), max_list_length, mean_depth_complexity, pixels_multi,
        samples_covered, samples_visible, fragments_pruned (built minus kept),
        peak_fragments (most fragments stored at once, a bound: the kept lists, the copy of
        them buffered by the one-pass build, and the scratch lists of the largest bands,
        one per thread), fragments_dropped_on_arrival (never stored: every
        covered sample already saw a nearer opaque fragment), fragments_dropped_late
        (stored before a nearer opaque fragment arrived, dropped at the end of the band),
        peak_band_fragments (most fragments one band held), fragments_buffered (kept
        fragments that went through the one-pass buffer).
    """
    return _abuffer(geometry, camera, front_mask, samples, opacity, True)


def _abuffer(geometry, camera, front_mask, samples, opacity, prune_early):
    """:func:`abuffer`; ``prune_early=False`` builds every fragment first, then sorts and
    prunes (the same lists; peak storage is the depth complexity): kept for the tests."""
    if samples > MAX_SAMPLES:
        raise ValueError(f"the A-buffer's coverage masks hold at most {MAX_SAMPLES} samples")
    tris = triangle_list(geometry, camera, front_mask, samples)
    h, w = tris.height, tris.width
    offsets = np.ascontiguousarray(tris.offsets, np.float64)
    S = len(offsets)
    nf = len(geometry.faces)
    if opacity is None:
        face_opacity = None
        tri_opaque = np.ones(len(tris), bool)
    else:
        face_opacity = np.asarray(opacity, np.float64).reshape(-1)
        if face_opacity.shape != (nf,):
            raise ValueError(f"opacity must have shape ({nf},), got {face_opacity.shape}")
        tri_opaque = np.ascontiguousarray(face_opacity[tris.face] >= 1.0)

    m = len(tris)
    coef = np.empty((m, 16), np.float64)
    flags = np.empty(m, np.int8)
    bbox = np.empty((m, 4), np.int32)
    if m:
        triangle_coefficients(tris.xy, tris.z, w, h, offsets, coef, flags, bbox)
    nbands = max(1, -(-h // _BAND_H))
    band_ptr, items = _bin_bands(bbox, flags, _BAND_H, nbands)
    nthreads = numba.get_num_threads()

    npix = h * w
    if prune_early:
        start, f_tri, f_face, f_z, f_mask, bs, ids, buffered = _build_pruned(
            coef, flags, bbox, band_ptr, items, offsets, w, h, nthreads, tri_opaque,
            tris.face)
        n_built = int(bs[:, 4].sum())
        max_built = int(bs[:, 5].max())
        multi = int(bs[:, 6].sum())
        max_kept = int(bs[:, 8].max())
        visible = int(bs[:, 9].sum())
        covered = bs[:, 0]
        n = int(start[-1])
        # at most: the kept lists, the buffered ones and the scratch lists of one band per
        # thread
        peak = n + buffered + int(np.sort(bs[:, 3])[::-1][:nthreads].sum())
        extra = dict(fragments_buffered=buffered,
                     fragments_dropped_on_arrival=int(bs[:, 1].sum()),
                     fragments_dropped_late=int(bs[:, 2].sum()),
                     peak_band_fragments=int(bs[:, 3].max() if len(bs) else 0))
    else:
        start, f_tri, f_z, f_mask, built, covered = _build_then_prune(
            coef, flags, bbox, band_ptr, items, offsets, w, h, nthreads, tri_opaque)
        n_built = int(built.sum())
        n = int(start[-1])
        peak = n_built + (n if n < n_built else 0)
        extra = {}
        max_built = int(built.max()) if npix else 0
        multi = int(np.count_nonzero(built > 1))
        ids = np.empty((h, w, S), np.int32)
        nearest_ids(start, f_tri, f_mask, coef, offsets, w, h, ids)
        f_face = tris.face[f_tri] if m else np.empty(0, np.int32)
        max_kept = int(np.diff(start).max()) if npix else 0
        visible = int(np.count_nonzero(ids >= 0))
    lists = FragmentLists(pixel_start=start, frag_tri=f_tri, frag_face=f_face,
                         frag_z=f_z, frag_mask=f_mask, tris=tris, coef=coef, flags=flags,
                         opacity=face_opacity, width=w, height=h, samples=S)
    stats = dict(method="abuffer", fragments_built=n_built, fragments=n,
                 max_list_length=max_kept,
                 max_list_length_built=max_built,
                 mean_depth_complexity=float(n_built / npix) if npix else 0.0,
                 pixels_multi=multi, samples_covered=int(covered.sum()),
                 samples_visible=visible,
                 transparent_triangles=int(np.count_nonzero(~tri_opaque)),
                 fragments_pruned=n_built - n, peak_fragments=peak, **extra)
    return fragments_from_ids(tris, ids, stats, lists, reuse_ids=True)  # ids: scratch


def _build_pruned(coef, flags, bbox, band_ptr, items, offsets, w, h, nthreads, tri_opaque,
                  face):
    """Lists pruned while they are built (:func:`build_pruned_lists`): one pass that counts
    and writes each band into a buffer of twice the pixels (enough for an opaque scene),
    the bands gathered into place; the bands that did not fit are built again straight
    into place.

    Returns (pixel_start, frag_tri, frag_face, frag_z, frag_mask, band stats, ids,
    fragments buffered)."""
    npix = h * w
    nbands = len(band_ptr) - 1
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
    build_pruned_lists(coef, flags, bbox, band_ptr, items, offsets, w, h, _BAND_H, nthreads,
                       tri_opaque, 2, every, start, start, b_tri, b_z, b_mask, band_off, bs,
                       ids)
    base = np.zeros(nbands + 1, np.int64)
    np.cumsum(bs[:, 7], out=base[1:])
    n = int(base[-1])
    buffered = int(bs[band_off >= 0, 7].sum())
    f_tri = np.empty(n, np.int32)
    f_face = np.empty(n, face.dtype)
    f_z = np.empty(n, np.float64)
    f_mask = np.empty(n, np.uint64)
    gather_bands(band_off, base, w, _BAND_H, face, b_tri, b_z, b_mask, start, f_tri,
                 f_face, f_z, f_mask)
    del b_tri, b_z, b_mask
    again = np.flatnonzero(band_off < 0).astype(np.int64)
    if len(again):
        build_pruned_lists(coef, flags, bbox, band_ptr, items, offsets, w, h, _BAND_H,
                           nthreads, tri_opaque, 1, again, start, start[:-1], f_tri,
                           f_z, f_mask, band_off, bs, ids)
        for b in again:
            f_face[base[b]:base[b + 1]] = face[f_tri[base[b]:base[b + 1]]]
    return start, f_tri, f_face, f_z, f_mask, bs, ids, buffered


def _build_then_prune(coef, flags, bbox, band_ptr, items, offsets, w, h, nthreads,
                      tri_opaque):
    """Every fragment built (count, fill), sorted, then pruned and compacted."""
    npix = h * w
    counts = np.zeros(npix, np.int64)
    dummy_i = np.empty(0, np.int32)
    dummy_z = np.empty(0, np.float64)
    dummy_m = np.empty(0, np.uint64)
    covered = build_lists(coef, flags, bbox, band_ptr, items, offsets, w, h, _BAND_H,
                          nthreads, False, counts, counts, dummy_i, dummy_z, dummy_m)
    start = np.zeros(npix + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    n_built = int(start[-1])
    f_tri = np.empty(n_built, np.int32)
    f_z = np.empty(n_built, np.float64)
    f_mask = np.empty(n_built, np.uint64)
    cursor = start[:-1].copy()
    build_lists(coef, flags, bbox, band_ptr, items, offsets, w, h, _BAND_H, nthreads, True,
                counts, cursor, f_tri, f_z, f_mask)
    sort_lists(start, f_tri, f_z, f_mask)
    keep = np.empty(n_built, np.bool_)
    kept = prune_lists(start, f_tri, f_mask, coef, tri_opaque, offsets, w, keep)
    new_start = np.zeros(npix + 1, np.int64)
    np.cumsum(kept, out=new_start[1:])
    n = int(new_start[-1])
    if n < n_built:
        o_tri = np.empty(n, np.int32)
        o_z = np.empty(n, np.float64)
        o_mask = np.empty(n, np.uint64)
        compact_lists(start, new_start, keep, f_tri, f_z, f_mask, o_tri, o_z, o_mask)
        start, f_tri, f_z, f_mask = new_start, o_tri, o_z, o_mask
    return start, f_tri, f_z, f_mask, counts, covered


METHOD = Method("abuffer", "visibility", abuffer,
                "A-buffer (Carpenter): per-pixel surface lists with coverage masks and "
                "opacity (section 5.1, method 3)",
                needs=frozenset({"face_opacity", "subsamples"}),
                produces=frozenset({"fragment_lists"}), equivalent="zbuffer",
                figures=("abuffer_fragments", "abuffer_zoom"),
                explain="renderlab.explain.abuffer")


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
