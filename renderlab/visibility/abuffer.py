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

Lists are built in two compiled passes over row bands (count, then fill), sorted per pixel,
then *pruned*: a fragment is dropped when every sample it covers already sees a nearer
opaque fragment (the A-buffer's hidden-fragment removal; with no transparency only the
visible fragments remain). Per-sample visibility is decided from exact per-sample depths
(each fragment's plane evaluated at the sample with the rasterizer's own expressions), so
interpenetrating surfaces are ordered per sample, not per pixel.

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
        for j in range(width):
            p = i * width + j
            for s in range(S):
                ids[i, j, s] = -1
            bz = np.full(S, np.inf)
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
        samples_covered, samples_visible.
    """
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
    max_built = int(counts.max()) if npix else 0
    multi = int(np.count_nonzero(counts > 1))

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
    del keep

    ids = np.empty((h, w, S), np.int32)
    nearest_ids(start, f_tri, f_mask, coef, offsets, w, h, ids)
    lists = FragmentLists(pixel_start=start, frag_tri=f_tri,
                         frag_face=(tris.face[f_tri] if m else np.empty(0, np.int32)),
                         frag_z=f_z, frag_mask=f_mask, tris=tris, coef=coef, flags=flags,
                         opacity=face_opacity, width=w, height=h, samples=S)
    lengths = np.diff(start)
    stats = dict(method="abuffer", fragments_built=n_built, fragments=n,
                 max_list_length=int(lengths.max()) if npix else 0,
                 max_list_length_built=max_built,
                 mean_depth_complexity=float(n_built / npix) if npix else 0.0,
                 pixels_multi=multi, samples_covered=int(covered.sum()),
                 samples_visible=int(np.count_nonzero(ids >= 0)),
                 transparent_triangles=int(np.count_nonzero(~tri_opaque)))
    return fragments_from_ids(tris, ids, stats, lists)


METHOD = Method("abuffer", "visibility", abuffer,
                "A-buffer (Carpenter): per-pixel surface lists with coverage masks and "
                "opacity (section 5.1, method 3)",
                needs=frozenset({"face_opacity", "subsamples"}),
                produces=frozenset({"fragment_lists"}), equivalent="zbuffer")


def _refresh_caches():
    from renderlab._jit import refresh_module_caches
    from renderlab import tolerances
    from renderlab.raster import fragment_lists, rasterize, setup

    refresh_module_caches(globals(), (rasterize.__file__, setup.__file__,
                                      fragment_lists.__file__, tolerances.__file__))


_refresh_caches()
