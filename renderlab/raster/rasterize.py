"""Compiled rasterization: band binning, edge functions with a top-left fill rule, the
depth buffer, and the resolve into a :class:`~renderlab.raster.fragments.FragmentBuffer`.

The inside test, the edge setup and the depth are the raster core's
(:mod:`renderlab.raster.core`), which every visible-surface method shares; this module
evaluates them band by band, with each sample row's part of the edge functions computed
once.

Edge functions
--------------
For a directed edge a -> b and a sample p the edge function is
``E = (bx - ax) (py - ay) - (by - ay) (px - ax)``, evaluated in float64 DIRECTLY at every
sample (never accumulated incrementally). Each edge is computed from its canonical endpoint
order (lexicographically smaller raster (x, y) first) and negated when the triangle uses the
edge the other way round, so two triangles sharing an edge compute bitwise-opposite values
at every sample. The triangle's own orientation is folded in too (both windings are
rasterized: culling is ``front_mask``'s job), so a sample is inside when all three values
are positive.

Fill rule
---------
A sample exactly on an edge (E == 0) belongs to the triangle for which the edge is a
*top-left* edge: with the edge written as ``E = A (py - oy) - B (px - ox)`` (inside
positive), the edge is top-left when ``B < 0`` or ``B == 0 and A > 0``. This is the same as
moving every sample by an infinitesimal ``(e, e*eta)`` (0 < eta << 1) before testing, so each
sample of a watertight tessellation is covered exactly once, on edges and at vertices.

Depth
-----
The test uses NDC z, which is affine in screen space, interpolated with the screen-space
barycentrics ``E_k / (2 area)``; less is nearer. The fragment's stored depth (view depth
along ``forward``) and barycentrics are perspective-correct: screen barycentrics ``l_k``
become ``l_k / w_k`` renormalized, then composed with a clipped sub-triangle's vertex
barycentrics in its original triangle. Only the winning fragment of each sample is resolved.

Parallelism
-----------
The image is split into bands of rows; thread t takes bands t, t + T, t + 2T, ... (balanced
for objects anywhere in the frame), each with its own band-sized depth and id buffers, and
loops over the triangles binned to that band in submission order. No two threads write
the same sample.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for
from renderlab.raster.core import edge_inside, edge_setup, plane_depth, triangle_setup
from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.setup import CLIP, DRAW, ScreenTriangles, prepare, triangle_bbox
from renderlab.scratch import POOL
from renderlab.tolerances import TOL

__all__ = ["rasterize", "draw_faces", "coverage_counts", "fill_bins", "raster_bands",
           "row_terms", "edge_setup", "MODE_DEPTH", "MODE_OVERWRITE", "MODE_COUNT"]

#: Rasterizer modes: depth buffer, overwrite in submission order, coverage count.
MODE_DEPTH, MODE_OVERWRITE, MODE_COUNT = 0, 1, 2


@njit(cache=True, parallel=True)
def fill_bins(status, bands, sub_face, sub_status, sub_bands, sub_chunk_start, starts,
              chunk_size, nthreads, items):
    """Write each band's triangle list, in submission order.

    Parameters
    ----------
    status : (nf,) int8
    bands : (nf, 2) int32
    sub_face : (m,) int32
        Parent face of each sub-triangle (ascending).
    sub_status : (m,) int8
    sub_bands : (m, 2) int32
    sub_chunk_start : (nchunks,) int64
        First sub-triangle whose parent is in each chunk.
    starts : (nbands, nchunks) int64
        Where chunk c's entries for band b begin in ``items`` (band-major prefix sum).
    chunk_size, nthreads : int
    items : (total,) int32
        Out: triangle references (face ``f`` or sub-triangle ``-(s + 2)``).
    """
    nf = status.shape[0]
    nchunks = starts.shape[1]
    nsub = sub_face.shape[0]
    for t in prange(nthreads):
        for c in range(t, nchunks, nthreads):
            pos = starts[:, c].copy()
            cur = sub_chunk_start[c]
            for f in range(c * chunk_size, min(nf, (c + 1) * chunk_size)):
                st = status[f]
                if st == DRAW:
                    for b in range(bands[f, 0], bands[f, 1] + 1):
                        items[pos[b]] = f
                        pos[b] += 1
                elif st == CLIP:
                    while cur < nsub and sub_face[cur] == f:
                        if sub_status[cur] == DRAW:
                            for b in range(sub_bands[cur, 0], sub_bands[cur, 1] + 1):
                                items[pos[b]] = -(cur + 2)
                                pos[b] += 1
                        cur += 1


#: Spans are only computed for triangles at least this many pixels wide (narrower ones
#: test every sample of their bounding box).
_SPAN_MIN_WIDTH = 6
#: An edge constrains the span only where |B| > _SPAN_SLOPE * |A| (``TOL.span_slope``).
_SPAN_SLOPE = TOL.span_slope


@njit(cache=True)
def _span(er, a, b, ox, dxs, jl, jr):
    """Narrow the column range [jl, jr] of one sample row to where edge E >= 0 may hold.

    Only a speed-up: the exact edge tests still decide every sample, and the span keeps a
    one-pixel margin around the computed crossing, so rounding here never drops a sample.
    """
    if b > _SPAN_SLOPE * abs(a):
        # E decreasing in px: inside for px <= ox + er / b
        xr = ox + er / b - dxs + 1.0
        if xr < jr:
            jr = int(np.floor(xr)) if xr > jl - 1.0 else jl - 1
    elif b < -_SPAN_SLOPE * abs(a):
        xl = ox + er / b - dxs - 1.0
        if xl > jl:
            jl = int(np.ceil(xl)) if xl < jr + 1.0 else jr + 1
    return jl, jr


@njit(cache=True)
def row_terms(py, dxs, a0, b0, ox0, oy0, a1, b1, ox1, oy1, a2, b2, ox2, oy2, j0, j1, wide):
    """One sample row of a triangle: the row's part ``A (py - oy)`` of its three edge
    functions, and the columns ``[jl, jr]`` of ``[j0, j1]`` that may be inside (narrowed
    by :func:`_span` when ``wide``, else all of them).

    Parameters
    ----------
    py, dxs : float
        The row's y and the sample's column offset.
    a0, b0, ox0, oy0, ..., oy2 : float
        The three edges (:func:`renderlab.raster.core.edge_setup`).
    j0, j1 : int
        The triangle's sample bounding box columns.
    wide : bool

    Returns
    -------
    e0r, e1r, e2r : float
    jl, jr : int
    """
    e0r = a0 * (py - oy0)
    e1r = a1 * (py - oy1)
    e2r = a2 * (py - oy2)
    jl, jr = j0, j1
    if wide:
        jl, jr = _span(e0r, a0, b0, ox0, dxs, jl, jr)
        jl, jr = _span(e1r, a1, b1, ox1, dxs, jl, jr)
        jl, jr = _span(e2r, a2, b2, ox2, dxs, jl, jr)
    return e0r, e1r, e2r, jl, jr


@njit(cache=True)
def _inside_at(px, e0r, b0, ox0, t0, e1r, b1, ox1, t1, e2r, b2, ox2, t2):
    """The raster core's inside test at column ``px`` of a sample row whose edge terms
    ``A (py - oy)`` are ``e0r, e1r, e2r`` (:func:`renderlab.raster.core.covers` with the
    row's part computed once): ``inside, e0, e1, e2``."""
    e0 = e0r - b0 * (px - ox0)
    e1 = e1r - b1 * (px - ox1)
    e2 = e2r - b2 * (px - ox2)
    return edge_inside(e0, t0) & edge_inside(e1, t1) & edge_inside(e2, t2), e0, e1, e2


@njit(cache=True, parallel=True)
def raster_bands(width, height, offsets, band_h, nthreads, band_ptr, items, faces, scr,
                 attr, sub_face, sub_scr, sub_attr, sub_bary, mode, prim, depth, bary,
                 counters):
    """Rasterize every band and resolve its samples into the output buffers.

    Parameters
    ----------
    width, height : int
    offsets : (S, 2) float64
        Sample offsets (dx, dy) from the pixel's top-left corner.
    band_h, nthreads : int
    band_ptr : (nbands + 1,) int64
        Band b's triangles are ``items[band_ptr[b]:band_ptr[b + 1]]``.
    items : (total,) int32
        Triangle references (face ``f``, or sub-triangle ``-(s + 2)``).
    faces : (nf, 3) int32
    scr : (nv, 4) float64
        Raster x, y, NDC z, outcode per vertex.
    attr : (nv, 2) float64
        1/w and view depth per vertex.
    sub_face : (m,) int32
    sub_scr : (m, 3, 3) float64
    sub_attr : (m, 3, 2) float64
    sub_bary : (m, 3, 3) float64
    mode : int
        ``MODE_DEPTH``: the depth buffer. ``MODE_OVERWRITE``: no depth test, every covered
        sample is overwritten in submission order. ``MODE_COUNT``: ``prim`` receives the
        number of triangles covering each sample (a fill-rule check; depth and bary are
        left untouched).
    prim : (H * W * S,) int32
        Out: visible face per sample, -1 for none (coverage count in ``MODE_COUNT``).
    depth : (H * W * S,) float32
        Out: view depth, +inf for none.
    bary : (H * W * S * 2,) float32
        Out: perspective-correct (b1, b2) in the original triangle (0 for none).
    counters : (nbands, 3) int64
        Out: covered samples, samples written, samples visible, per band.
    """
    S = offsets.shape[0]
    WS = width * S
    nbands = band_ptr.shape[0] - 1
    oxmin = offsets[:, 0].min()
    oxmax = offsets[:, 0].max()
    oymin = offsets[:, 1].min()
    oymax = offsets[:, 1].max()
    for t in prange(nthreads):
        zb = np.empty(band_h * WS)
        rb = np.empty(band_h * WS, np.int32)
        for band in range(t, nbands, nthreads):
            r0 = band * band_h
            r1 = min(height, r0 + band_h) - 1
            nloc = (r1 - r0 + 1) * WS
            rinit = 0 if mode == MODE_COUNT else -1
            for k in range(nloc):
                zb[k] = np.inf
                rb[k] = rinit
            covered = 0
            written = 0
            for it in range(band_ptr[band], band_ptr[band + 1]):
                ref = items[it]
                if ref >= 0:
                    v0, v1, v2 = faces[ref, 0], faces[ref, 1], faces[ref, 2]
                    x0, y0, z0 = scr[v0, 0], scr[v0, 1], scr[v0, 2]
                    x1, y1, z1 = scr[v1, 0], scr[v1, 1], scr[v1, 2]
                    x2, y2, z2 = scr[v2, 0], scr[v2, 1], scr[v2, 2]
                else:
                    q = -ref - 2
                    x0, y0, z0 = sub_scr[q, 0, 0], sub_scr[q, 0, 1], sub_scr[q, 0, 2]
                    x1, y1, z1 = sub_scr[q, 1, 0], sub_scr[q, 1, 1], sub_scr[q, 1, 2]
                    x2, y2, z2 = sub_scr[q, 2, 0], sub_scr[q, 2, 1], sub_scr[q, 2, 2]
                (ok, inva, a0, b0, ox0, oy0, t0, a1, b1, ox1, oy1, t1, a2, b2, ox2, oy2,
                 t2) = triangle_setup(x0, y0, x1, y1, x2, y2)
                if not ok:
                    continue
                i0, i1, j0, j1 = triangle_bbox(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin,
                                               oymax, width, height)
                i0 = max(i0, r0)
                i1 = min(i1, r1)
                wide = j1 - j0 + 1 >= _SPAN_MIN_WIDTH
                for i in range(i0, i1 + 1):
                    for s in range(S):
                        dxs = offsets[s, 0]
                        e0r, e1r, e2r, jl, jr = row_terms(
                            i + offsets[s, 1], dxs, a0, b0, ox0, oy0, a1, b1, ox1, oy1, a2,
                            b2, ox2, oy2, j0, j1, wide)
                        # local layout (row, sample, column): this loop is contiguous;
                        # unsigned indices and branch-free selects let LLVM vectorize it
                        lbase = (i - r0) * WS + s * width
                        if mode == MODE_DEPTH:
                            for j in range(jl, jr + 1):
                                ins, e0, e1, e2 = _inside_at(j + dxs, e0r, b0, ox0, t0, e1r,
                                                             b1, ox1, t1, e2r, b2, ox2, t2)
                                z = plane_depth(e0, e1, e2, z0, z1, z2, inva)
                                k = np.uint64(lbase + j)
                                old = zb[k]
                                take = ins & (z < old)
                                zb[k] = z if take else old
                                rb[k] = ref if take else rb[k]
                                covered += ins
                                written += take
                        else:
                            for j in range(jl, jr + 1):
                                ins = _inside_at(j + dxs, e0r, b0, ox0, t0, e1r, b1, ox1, t1,
                                                 e2r, b2, ox2, t2)[0]
                                k = np.uint64(lbase + j)
                                if mode == MODE_OVERWRITE:
                                    rb[k] = ref if ins else rb[k]
                                else:
                                    rb[k] += ins
                                covered += ins
                                written += ins
            # resolve the band: perspective-correct barycentrics and depth of the winners
            visible = 0
            gbase = r0 * WS
            if mode == MODE_COUNT:
                for i in range(r0, r1 + 1):
                    for j in range(width):
                        for s in range(S):
                            c = rb[(i - r0) * WS + s * width + j]
                            prim[gbase + (i - r0) * WS + j * S + s] = c
                            visible += c > 0
                counters[band, 0] = covered
                counters[band, 1] = written
                counters[band, 2] = visible
                continue
            last = -1
            x0 = y0 = ux = uy = vx = vy = den = 0.0
            w0 = w1 = w2 = d0 = d1 = d2 = 0.0
            pf = 0
            q = 0
            for i in range(r0, r1 + 1):
                for j in range(width):
                    for s in range(S):
                        ref = rb[(i - r0) * WS + s * width + j]
                        g = gbase + (i - r0) * WS + j * S + s
                        if ref == -1:
                            prim[g] = -1
                            depth[g] = np.inf
                            bary[2 * g] = 0.0
                            bary[2 * g + 1] = 0.0
                            continue
                        visible += 1
                        if ref != last:
                            last = ref
                            if ref >= 0:
                                v0, v1, v2 = faces[ref, 0], faces[ref, 1], faces[ref, 2]
                                x0, y0 = scr[v0, 0], scr[v0, 1]
                                ux, uy = scr[v1, 0] - x0, scr[v1, 1] - y0
                                vx, vy = scr[v2, 0] - x0, scr[v2, 1] - y0
                                w0, d0 = attr[v0, 0], attr[v0, 1]
                                w1, d1 = attr[v1, 0], attr[v1, 1]
                                w2, d2 = attr[v2, 0], attr[v2, 1]
                                pf = ref
                            else:
                                q = -ref - 2
                                x0, y0 = sub_scr[q, 0, 0], sub_scr[q, 0, 1]
                                ux, uy = sub_scr[q, 1, 0] - x0, sub_scr[q, 1, 1] - y0
                                vx, vy = sub_scr[q, 2, 0] - x0, sub_scr[q, 2, 1] - y0
                                w0, d0 = sub_attr[q, 0, 0], sub_attr[q, 0, 1]
                                w1, d1 = sub_attr[q, 1, 0], sub_attr[q, 1, 1]
                                w2, d2 = sub_attr[q, 2, 0], sub_attr[q, 2, 1]
                                pf = sub_face[q]
                            den = ux * vy - vx * uy
                        # screen barycentrics up to the common factor 2*area, which
                        # cancels in the perspective-correct normalization
                        rx = j + offsets[s, 0] - x0
                        ry = i + offsets[s, 1] - y0
                        l1 = rx * vy - vx * ry
                        l2 = ux * ry - rx * uy
                        q0 = (den - l1 - l2) * w0
                        q1 = l1 * w1
                        q2 = l2 * w2
                        iq = 1.0 / (q0 + q1 + q2)
                        c0, c1, c2 = q0 * iq, q1 * iq, q2 * iq
                        depth[g] = c0 * d0 + c1 * d1 + c2 * d2
                        prim[g] = pf
                        if ref >= 0:
                            bary[2 * g] = c1
                            bary[2 * g + 1] = c2
                        else:
                            bary[2 * g] = (c0 * sub_bary[q, 0, 1] + c1 * sub_bary[q, 1, 1]
                                           + c2 * sub_bary[q, 2, 1])
                            bary[2 * g + 1] = (c0 * sub_bary[q, 0, 2] + c1 * sub_bary[q, 1, 2]
                                               + c2 * sub_bary[q, 2, 2])
            counters[band, 0] = covered
            counters[band, 1] = written
            counters[band, 2] = visible


def _bins(tris: ScreenTriangles):
    """Band pointers (nbands + 1,) int64 and the triangle references (total,) int32."""
    hist = tris.hist
    nchunks, nbands = hist.shape
    flat = hist.T.ravel()
    starts = np.zeros(flat.size + 1, np.int64)
    np.cumsum(flat, out=starts[1:])
    total = int(starts[-1])
    band_ptr = np.ascontiguousarray(starts[::nchunks][: nbands + 1])
    band_ptr[-1] = total
    starts = np.ascontiguousarray(starts[:-1].reshape(nbands, nchunks))
    items = np.empty(total, np.int32)
    sub_chunk_start = np.searchsorted(
        tris.sub_face, np.arange(nchunks, dtype=np.int64) * tris.chunk_size).astype(np.int64)
    if total:
        fill_bins(tris.status, tris.bands, tris.sub_face, tris.sub_status, tris.sub_bands,
                  sub_chunk_start, starts, tris.chunk_size, numba.get_num_threads(), items)
    return band_ptr, items


def _run(tris: ScreenTriangles, mode: int):
    h, w = tris.height, tris.width
    s = len(tris.offsets)
    with threads_for(len(tris.status)):
        band_ptr, items = _bins(tris)
    # lent (renderlab.scratch): the FragmentBuffer leaves in the Result, and its pages come
    # back warm for a later render once that is dropped
    prim = POOL.lend((h, w, s), np.int32)
    depth = POOL.lend((h, w, s), np.float32)
    bary = POOL.lend((h, w, s, 2), np.float32)
    counters = np.zeros((tris.nbands, 3), np.int64)
    if h * w * s:
        with threads_for(h * w * s + len(items)):
            raster_bands(w, h, tris.offsets, tris.band_h, numba.get_num_threads(), band_ptr,
                         items, tris.faces, tris.scr, tris.attr, tris.sub_face, tris.sub_scr,
                         tris.sub_attr, tris.sub_bary, mode, prim.reshape(-1),
                         depth.reshape(-1), bary.reshape(-1), counters)
    return prim, depth, bary, counters.sum(axis=0)


def coverage_counts(tris: ScreenTriangles) -> np.ndarray:
    """How many triangles cover each sample, with the rasterizer's own edge code.

    Parameters
    ----------
    tris : ScreenTriangles

    Returns
    -------
    (H, W, S) int32
        0 where nothing covers a sample; a watertight, non-overlapping tessellation gives
        exactly 1 inside its outline.
    """
    return _run(tris, MODE_COUNT)[0]


def rasterize(tris: ScreenTriangles, depth_test: bool = True) -> FragmentBuffer:
    """Rasterize prepared triangles into a FragmentBuffer.

    Parameters
    ----------
    tris : ScreenTriangles
        From :func:`renderlab.raster.setup.prepare`.
    depth_test : bool
        True: the depth buffer (nearest NDC z wins, first drawn on ties). False: no depth
        test, later triangles overwrite earlier ones (``backface_only``).

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S) int32, ``depth`` (H, W, S) float32, ``bary`` (H, W, S, 2)
        float32; ``stats`` holds the setup counters plus ``samples_covered`` (inside tests
        passed), ``samples_written`` (buffer writes) and ``samples_visible``.
    """
    mode = MODE_DEPTH if depth_test else MODE_OVERWRITE
    prim, depth, bary, c = _run(tris, mode)
    stats = dict(tris.stats)
    stats.update(samples_covered=int(c[0]), samples_written=int(c[1]),
                 samples_visible=int(c[2]), bands=int(tris.nbands),
                 depth_test=bool(depth_test))
    return FragmentBuffer(prim=prim, depth=depth, bary=bary, offsets=tris.offsets,
                          stats=stats)



def draw_faces(geometry, camera, front_mask, samples: int, *, depth_test: bool,
               method: str, pattern: str = "grid") -> FragmentBuffer:
    """Set up and rasterize a scene: :func:`renderlab.raster.setup.prepare`, then
    :func:`rasterize`, with ``stats["method"] = method``.

    The run of the depth buffer (``depth_test=True``) and of back-face detection alone
    (``depth_test=False``); the arguments are a visible-surface method's
    (:mod:`renderlab.visibility`).
    """
    frags = rasterize(prepare(geometry, camera, front_mask, samples, pattern),
                      depth_test=depth_test)
    return dataclasses.replace(frags, stats={**frags.stats, "method": method})

from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
