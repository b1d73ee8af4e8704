"""The A-buffer method (Carpenter 1984; course section 5.1, method 3), an image-space
method: the depth buffer's descendant in which each pixel references a list of the
surfaces that contribute to it, so transparent surfaces can be composed.

Each fragment of a pixel's list (:class:`~renderlab.raster.fragment_lists.FragmentLists`,
flat arrays rather than linked lists) holds the chapter's surface data:

* ``frag_tri`` / ``frag_face``: the *surface identifier* (screen triangle, original face);
* ``frag_z``: the *depth*, NDC z of the triangle's plane at the pixel centre (smaller is
  nearer); each list is in depth order, ties in submission order;
* ``frag_mask``: the *percent of area coverage*, as a coverage mask over the pixel's
  sub-pixel samples (bit ``s`` set where the triangle covers sample ``s``, with the depth
  buffer's inside test and top-left rule); ``popcount(mask) / S`` is the area fraction;
* the *opacity* is a per-face table (``opacity=``); the *RGB intensity* is computed by the
  shading stage, which composes each sample front to back
  (:func:`renderlab.shading.composite.composite`);
* ``pixel_start`` is the *pointer to the next surface*: pixel ``p = i*W + j`` owns entries
  ``pixel_start[p]:pixel_start[p+1]``. The chapter's depth field sign (``>= 0``: a single
  surface, ``< 0``: a list) is the list's length (``stats['pixels_multi']`` counts the
  pixels with more than one fragment built).

A fragment hidden at every sample it covers by a nearer opaque one cannot contribute, so
it is not kept: with only opaque surfaces a pixel's list holds its visible surfaces only.

``render.coverage: exact`` makes the percent of area coverage exact: each fragment also
holds ``frag_area``, its triangle clipped to the pixel square (Sutherland-Hodgman, then the
shoelace area: :mod:`renderlab.raster.pixel_area`), and a triangle that touches a pixel
between its samples gets a fragment there too (mask 0). The masks still decide which
fragment hides which; the compositing weighs each fragment by its exact visible area
(:mod:`renderlab.shading.exact_coverage`). ``render.sample_pattern`` moves the samples
(:func:`renderlab.raster.samples.sample_offsets`).

- :mod:`.reference`: the method as the chapter states it, plain Python (slow: small
  images);
- :mod:`.kernel`: the same lists built band by band in compiled code (the default);
- :mod:`.explain`: the figures, fragments per pixel and a zoom on an edge pixel.

``render.abuffer.implementation: reference`` runs the readable one.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from renderlab.raster.fragment_lists import FragmentLists
from renderlab.raster.fragments import FragmentBuffer
from renderlab.registry import Method, MethodOptions

__all__ = ["abuffer", "AbufferOptions", "MAX_SAMPLES", "METHOD", "list_table"]

#: Coverage masks are uint64 bit sets.
MAX_SAMPLES = 64


class AbufferOptions(MethodOptions):
    """``render.abuffer``."""

    implementation: Literal["kernel", "reference"] = Field(
        "kernel", description="kernel: compiled, band by band, parallel; reference: the "
                              "readable plain Python version of the same lists (slow: "
                              "small images)")


def list_table(E, TL, inva, valid, z):
    """The per-triangle table the fragment lists carry for the shading stage.

    Parameters
    ----------
    E, TL, inva, valid, z :
        The raster core's table (:func:`renderlab.raster.core.table_of`).

    Returns
    -------
    coef : (m, 16) float64
        (A, B, ox, oy) of the three edges, the corners' NDC z, ``1 / (2 |area|)``: the
        layout of :mod:`renderlab.raster.fragment_lists`.
    flags : (m,) int8
        Bits 0-2: each edge's top-left flag; bit 3: drawable.
    """
    m = len(inva)
    coef = np.concatenate([E.reshape(m, 12), z.reshape(m, 3), inva.reshape(m, 1)], axis=1)
    flags = (TL.astype(np.int8) * np.array([1, 2, 4], np.int8)).sum(1).astype(np.int8)
    return np.ascontiguousarray(coef), flags | (valid.astype(np.int8) << 3)


def _pixel_boxes(xy, valid, w, h):
    """(m, 4) int32: rows i0, i1 and columns j0, j1 (inclusive) of every pixel each
    triangle's bounding box touches; empty where not valid."""
    lo = np.floor(xy.min(axis=1))
    hi = np.ceil(xy.max(axis=1)) - 1
    box = np.stack([np.clip(lo[:, 1], 0, h - 1), np.clip(hi[:, 1], -1, h - 1),
                    np.clip(lo[:, 0], 0, w - 1), np.clip(hi[:, 0], -1, w - 1)], axis=1)
    box[~valid] = (0, -1, 0, -1)
    box[(lo[:, 1] > h - 1) | (lo[:, 0] > w - 1)] = (0, -1, 0, -1)
    return box.astype(np.int32)


def _fragment_areas(start, f_tri, xy, w):
    """(n,) float64: each fragment's triangle clipped to its pixel (the compiled kernel)."""
    from renderlab.raster.pixel_area import fragment_areas

    out = np.empty(len(f_tri))
    if len(f_tri):
        fragment_areas(start, f_tri, np.ascontiguousarray(xy, np.float64), w, out)
    return out


def _stats(n_built, n_kept, max_kept, max_built, multi, covered, visible, npix, tri_opaque):
    """The counters both implementations report (the kernel adds its storage counters)."""
    return dict(method="abuffer", fragments_built=n_built, fragments=n_kept,
                max_list_length=max_kept, max_list_length_built=max_built,
                mean_depth_complexity=float(n_built / npix) if npix else 0.0,
                pixels_multi=multi, samples_covered=covered, samples_visible=visible,
                transparent_triangles=int(np.count_nonzero(~tri_opaque)),
                fragments_pruned=n_built - n_kept)


def abuffer(geometry, camera, front_mask=None, samples: int = 1, opacity=None, *,
            implementation: str = "kernel", pattern: str = "grid",
            coverage: str = "samples") -> FragmentBuffer:
    """Render visibility with an A-buffer: per-pixel fragment lists with coverage masks.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`); at most :data:`MAX_SAMPLES` samples.

    Parameters
    ----------
    opacity : (nf,) float or None
        Opacity of each face (``MaterialTable.opacity[geometry.face_material]``); faces
        with opacity >= 1 are opaque and hide what lies behind them. None: all opaque.
    implementation : {"kernel", "reference"}
    pattern : {"grid", "stratified", "halton"}
        Where the samples lie (:func:`renderlab.raster.samples.sample_offsets`).
    coverage : {"samples", "exact"}
        ``exact``: the lists also carry each fragment's area inside its pixel
        (``FragmentLists.frag_area``, the triangle clipped to the pixel square), which the
        compositing weighs the fragment by instead of its count of samples
        (:mod:`renderlab.shading.exact_coverage`).

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2): the nearest
        fragment of each sample (with only opaque faces, the depth buffer's result).
        ``lists``: the :class:`~renderlab.raster.fragment_lists.FragmentLists`. ``stats``
        (besides the setup counters): method, implementation, fragments_built (all
        (triangle, pixel) pairs with coverage; their mean per pixel is the depth
        complexity), fragments (kept after removing those hidden by opaque ones),
        max_list_length, max_list_length_built, mean_depth_complexity, pixels_multi,
        samples_covered, samples_visible, transparent_triangles, fragments_pruned (built
        minus kept). The kernel adds its storage counters: peak_fragments (a bound on the
        fragments stored at once: the kept lists, the copy of them buffered by the
        one-pass build and the lists of the largest bands, one per thread),
        fragments_dropped_on_arrival (never stored: every covered sample already saw a
        nearer opaque fragment), fragments_dropped_late (stored before a nearer opaque
        fragment arrived, dropped at the end of the band), peak_band_fragments (most
        fragments one band held), fragments_buffered (kept fragments that went through the
        one-pass buffer).
    """
    from renderlab.raster.core import table_of
    from renderlab.raster.triangles import fragments_from_ids, triangle_list
    from renderlab.visibility.abuffer import kernel, reference

    if samples > MAX_SAMPLES:
        raise ValueError(f"the A-buffer's coverage masks hold at most {MAX_SAMPLES} samples")
    if coverage not in ("samples", "exact"):
        raise ValueError(f"coverage must be samples or exact, got {coverage!r}")
    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    h, w = tris.height, tris.width
    offsets = np.ascontiguousarray(tris.offsets, np.float64)
    nf = len(geometry.faces)
    if opacity is None:
        face_opacity = None
        tri_opaque = np.ones(len(tris), bool)
    else:
        face_opacity = np.asarray(opacity, np.float64).reshape(-1)
        if face_opacity.shape != (nf,):
            raise ValueError(f"opacity must have shape ({nf},), got {face_opacity.shape}")
        tri_opaque = np.ascontiguousarray(face_opacity[tris.face] >= 1.0)
    E, TL, inva, valid, z = table_of(tris)
    tab = (E, TL, inva, z)
    npix = h * w
    if implementation == "reference":
        start, f_tri, f_z, f_mask, ids, c = reference.abuffer_lists(
            tris.xy, tab, valid, tri_opaque, offsets, w, h, coverage == "exact")
        f_face = tris.face[f_tri]
        stats = _stats(*c, npix=npix, tri_opaque=tri_opaque)
    else:
        exact = coverage == "exact"
        bbox = np.empty((len(tris), 4), np.int32)
        if exact:
            bbox[:] = _pixel_boxes(tris.xy, valid, w, h)
        elif len(tris):
            kernel.sample_boxes(tris.xy, valid, offsets, w, h, bbox)
        start, f_tri, f_face, f_z, f_mask, bs, ids, buffered, nthreads = kernel.fragment_lists(
            tab, bbox, offsets, w, h, tri_opaque, tris.face, tris.xy, exact)
        n = int(start[-1])
        stats = _stats(int(bs[:, 4].sum()), n, int(bs[:, 8].max()), int(bs[:, 5].max()),
                       int(bs[:, 6].sum()), int(bs[:, 0].sum()), int(bs[:, 9].sum()),
                       npix=npix, tri_opaque=tri_opaque)
        # at most: the kept lists, the buffered ones and the lists of one band per thread
        stats.update(peak_fragments=n + buffered + int(np.sort(bs[:, 3])[::-1][:nthreads].sum()),
                     fragments_buffered=buffered,
                     fragments_dropped_on_arrival=int(bs[:, 1].sum()),
                     fragments_dropped_late=int(bs[:, 2].sum()),
                     peak_band_fragments=int(bs[:, 3].max()))
    stats["implementation"] = implementation
    stats["coverage"] = coverage
    f_area = None
    if coverage == "exact":
        f_area = (reference.fragment_areas(start, f_tri, tris.xy, w)
                  if implementation == "reference" else _fragment_areas(start, f_tri, tris.xy, w))
    coef, flags = list_table(E, TL, inva, valid, z)
    lists = FragmentLists(pixel_start=start, frag_tri=f_tri, frag_face=f_face, frag_z=f_z,
                          frag_mask=f_mask, tris=tris, coef=coef, flags=flags,
                          opacity=face_opacity, width=w, height=h, samples=len(offsets),
                          frag_area=f_area)
    return fragments_from_ids(tris, ids, stats, lists, reuse_ids=True)  # ids: scratch


METHOD = Method("abuffer", "visibility", abuffer,
                "A-buffer (Carpenter): per-pixel surface lists with coverage masks and "
                "opacity (section 5.1, method 3)",
                options=AbufferOptions,
                needs=frozenset({"face_opacity", "subsamples", "sample_pattern",
                                 "coverage"}),
                produces=frozenset({"fragment_lists"}), equivalent="zbuffer",
                figures=("abuffer_fragments", "abuffer_zoom"),
                explain="renderlab.visibility.abuffer.explain")
