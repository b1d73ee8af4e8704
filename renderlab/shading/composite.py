"""Compositing the A-buffer's fragment lists: transparent surfaces, area-averaged.

For every sub-pixel sample the fragments covering it are walked front to back in the
sample's own depth order (each fragment's plane evaluated at the sample, ties to the first
submitted triangle), up to and including the first opaque one::

    C_s = sum_k  T_k * a_k * c_k,      T_k = prod_{l < k} (1 - a_l),
    A_s = sum_k  T_k * a_k             (= 1 - prod (1 - a_k) over the walked fragments)

with ``a_k`` the fragment's opacity (``MaterialTable.opacity`` of its face's material,
clipped to [0, 1]) and ``c_k`` its shaded colour at the sample. The pixel's colour and
alpha are the averages over its S samples (the course's "summing up all of its
sub-pixels"); uncovered samples add 0, so the result is premultiplied and the background
goes under it as ``rgb + (1 - alpha) * background``, like every other shading result.
Lists built with ``render.coverage: exact`` (``FragmentLists.frag_area``) have the weights
of their edge pixels scaled to each fragment's exact visible area before the averages
(:mod:`renderlab.shading.exact_coverage`).

Shading reuses the ordinary shading methods: layer ``k`` of every sample (its k-th
fragment in depth order) becomes a FragmentBuffer with exact per-sample depth and
barycentrics (:func:`~renderlab.raster.triangles.fragments_from_ids`); all layers are
stacked into one (L*H, W*S, 1) buffer (shading depends only on prim and bary, not on the
pixel position) and shaded in one call, so each needed (fragment, sample) is lit once.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.fragment_lists import FragmentLists, sample_order
from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.triangles import fragments_at_points, fragments_from_ids
from renderlab.scratch import POOL

__all__ = ["composite", "layer_ids"]


@njit(cache=True, parallel=True)
def _walk_layers(pixel_start, frag_tri, frag_mask, coef, tri_alpha, offsets, width, height,
                 maxlen, nl, ids, weight):
    """Walk every sample's fragments front to back, up to and including the first opaque.

    With an empty ``ids`` (L = 0) only count them into ``nl`` (H, W, S); else write each
    walked fragment's triangle into ``ids`` (L, H, W, S) and its weight ``T_k * a_k`` into
    ``weight``, padding with -1 and 0 past the last.
    """
    S = offsets.shape[0]
    L = ids.shape[0]
    for i in prange(height):
        zs = np.empty(maxlen + 1)
        ts = np.empty(maxlen + 1, np.int64)
        for j in range(width):
            p = i * width + j
            for s in range(S):
                n = sample_order(pixel_start, frag_tri, frag_mask, coef, p, s,
                                 j + offsets[s, 0], i + offsets[s, 1], zs, ts)
                trans = 1.0
                k = 0
                while k < n and (L == 0 or k < L):
                    t = ts[k]
                    a = tri_alpha[t]
                    if L:
                        ids[k, i, j, s] = t
                        weight[k, i, j, s] = trans * a
                    k += 1
                    if a >= 1.0:
                        break
                    trans *= 1.0 - a
                if L == 0:
                    nl[i, j, s] = k
                while k < L:
                    ids[k, i, j, s] = -1
                    weight[k, i, j, s] = 0.0
                    k += 1


@njit(cache=True, parallel=True)
def _accumulate(col, weight, rgb, alpha):
    """rgb[i, j] = mean_s sum_k weight[k, i, j, s] * col[k, i, j, s]; alpha likewise."""
    L, h, w, S = weight.shape
    inv = 1.0 / S
    for i in prange(h):
        for j in range(w):
            r = 0.0
            g = 0.0
            b = 0.0
            a = 0.0
            for k in range(L):
                for s in range(S):
                    wt = weight[k, i, j, s]
                    if wt != 0.0:
                        r += wt * col[k, i, j, s, 0]
                        g += wt * col[k, i, j, s, 1]
                        b += wt * col[k, i, j, s, 2]
                        a += wt
            rgb[i, j, 0] = r * inv
            rgb[i, j, 1] = g * inv
            rgb[i, j, 2] = b * inv
            alpha[i, j] = a * inv


def _lists_of(fragments) -> FragmentLists:
    lists = fragments.lists
    if not isinstance(lists, FragmentLists):
        raise ValueError("composite needs per-pixel fragment lists (FragmentBuffer.lists, "
                         "from a method that produces them: the A-buffer)")
    return lists


def _face_alpha(lists: FragmentLists, geometry, materials) -> np.ndarray:
    """(nf,) float64 opacity of every face, checked against what the lists were built with."""
    alpha = np.clip(np.asarray(materials.opacity, np.float64)[
        np.asarray(geometry.face_material, np.int64)], 0.0, 1.0)
    built = (np.ones(len(alpha)) if lists.opacity is None
             else np.clip(np.asarray(lists.opacity, np.float64), 0.0, 1.0))
    if built.shape != alpha.shape or np.any((built >= 1.0) & (alpha < 1.0)):
        raise ValueError("the A-buffer lists were pruned as opaque where the materials are "
                         "transparent: pass opacity= to abuffer()")
    return alpha


def _exact(lists: FragmentLists, tri_alpha, ids, weight):
    """Scale ``weight`` in place to exact coverage
    (:func:`renderlab.shading.exact_coverage.exact_weights`). Returns its counters and the
    fragments between the samples to add: (pixel (n,), triangle (n,), share (n,), point x
    (n,), point y (n,))."""
    from renderlab.shading.exact_coverage import between_points, exact_weights

    S = lists.samples
    full = np.uint64((1 << S) - 1) if S < 64 else np.uint64(0xFFFFFFFFFFFFFFFF)
    counts = np.zeros((lists.height, 3), np.int64)
    share = np.zeros(lists.n_fragments)
    xy = np.ascontiguousarray(lists.tris.xy, np.float64)
    exact_weights(lists.pixel_start, lists.frag_tri, lists.frag_mask, lists.frag_area, xy,
                  np.ascontiguousarray(tri_alpha, np.float64), full, lists.width,
                  lists.height, ids, weight, share, counts)
    c = counts.sum(axis=0)
    n = int(np.count_nonzero(share))
    pixel, tri = np.empty(n, np.int64), np.empty(n, np.int32)
    px, py, w = np.empty(n), np.empty(n), np.empty(n)
    n = between_points(lists.pixel_start, lists.frag_tri, share, xy, lists.width, pixel, tri,
                       w, px, py)
    return ({"exact_pixels": int(c[0]), "exact_fragments_sample_share": int(c[1]),
             "exact_fragments_lost": int(c[2]), "exact_fragments_between_samples": n},
            (pixel[:n], tri[:n], w[:n], px[:n], py[:n]))


def _add_between(lists, between, geometry, camera, materials, lights, specular, shade, rgb,
                 alpha) -> None:
    """Shade the fragments between the samples at their points and add them by share."""
    pixel, tri, w, px, py = between
    f, z, b = fragments_at_points(lists.tris, tri, px, py)
    n = len(f)
    fb = FragmentBuffer(prim=f.reshape(1, n, 1), depth=z.reshape(1, n, 1),
                        bary=b.reshape(1, n, 1, 2), offsets=np.array([[0.5, 0.5]]))
    col = np.asarray(shade(fb, geometry, camera, materials, lights, specular, stats={}),
                     np.float64).reshape(n, 3)
    flat_rgb = rgb.reshape(-1, 3)
    acc = flat_rgb.astype(np.float64)
    np.add.at(acc, pixel, w[:, None] * col)
    flat_rgb[:] = acc
    acc = alpha.reshape(-1).astype(np.float64)
    np.add.at(acc, pixel, w)
    alpha.reshape(-1)[:] = acc


def layer_ids(fragments, tri_alpha: np.ndarray, *, take=None):
    """Front-to-back layers of every sample, up to the first opaque fragment.

    Parameters
    ----------
    fragments : FragmentBuffer
        With ``lists`` (from :func:`renderlab.visibility.abuffer.abuffer`).
    tri_alpha : (m,) float64
        Opacity of every screen triangle (``TriangleList`` order), in [0, 1].
    take : callable, optional
        ``take(shape, dtype)`` gives the buffers (the compositing's scratch leases);
        default ``np.empty``.

    Returns
    -------
    ids : (L, H, W, S) int32
        ``TriangleList`` index of each sample's k-th fragment, -1 past its last.
    weight : (L, H, W, S) float64
        Its compositing weight ``T_k * a_k``.
    """
    take = np.empty if take is None else take
    lists = _lists_of(fragments)
    h, w, S = lists.height, lists.width, lists.samples
    offsets = np.ascontiguousarray(lists.tris.offsets, np.float64)
    maxlen = int(np.diff(lists.pixel_start).max()) if h * w else 0
    tri_alpha = np.ascontiguousarray(tri_alpha, np.float64)
    args = (lists.pixel_start, lists.frag_tri, lists.frag_mask, lists.coef, tri_alpha,
            offsets, w, h, maxlen)
    L = 0
    if maxlen:  # first pass: how many layers (every sample's count is written)
        nl = take((h, w, S), np.int32)
        _walk_layers(*args, nl, np.empty((0, 1, 1, 1), np.int32), np.empty((0, 1, 1, 1)))
        L = int(nl.max()) if nl.size else 0
    ids = take((L, h, w, S), np.int32)
    weight = take((L, h, w, S), np.float64)
    if L:
        _walk_layers(*args, nl, ids, weight)
    return ids, weight


def _composite_layers(fragments, lists, tri_alpha, geometry, camera, materials, lights,
                      specular, shade, stats, take):
    """:func:`composite`'s work, its full-size temporaries from ``take(shape, dtype)``;
    returns new rgb (H, W, 3) float32 and alpha (H, W) float32 arrays."""
    tris = lists.tris
    ids, weight = layer_ids(fragments, tri_alpha, take=take)
    L = ids.shape[0]
    h, w, S = lists.height, lists.width, lists.samples
    exact = between = None
    if lists.frag_area is not None:
        exact, between = _exact(lists, tri_alpha, ids, weight)
    rgb = np.zeros((h, w, 3), np.float32)
    alpha = np.zeros((h, w), np.float32)
    if L:
        prim = take((L, h, w, S), np.int32)
        depth = take((L, h, w, S), np.float32)
        bary = take((L, h, w, S, 2), np.float32)
        for k in range(L):  # one compiled pass per layer, into its slice of the stack
            fragments_from_ids(tris, ids[k], out=(prim[k], depth[k], bary[k]))
        stacked = FragmentBuffer(prim=prim.reshape(L * h, w * S, 1),
                                 depth=depth.reshape(L * h, w * S, 1),
                                 bary=bary.reshape(L * h, w * S, 1, 2),
                                 offsets=np.array([[0.5, 0.5]]))
        shade_stats = {}
        col = shade(stacked, geometry, camera, materials, lights, specular, stats=shade_stats)
        col = np.ascontiguousarray(col, np.float32).reshape(L, h, w, S, 3)
        _accumulate(col, weight, rgb, alpha)
        if stats is not None:
            stats.update(shade_stats)
    if between is not None and len(between[0]):
        _add_between(lists, between, geometry, camera, materials, lights, specular, shade,
                     rgb, alpha)
    if stats is not None and exact is not None:
        stats.update(exact)
    if stats is not None:
        stats["composite_layers"] = int(L)
        stats["samples_composited"] = int(np.count_nonzero(ids >= 0))
    return rgb, alpha


def composite(fragments, geometry, camera, materials, lights, specular="phong",
              shade_method="phong", *, stats=None):
    """Shade and composite the A-buffer's fragments front to back, area-averaged.

    Parameters
    ----------
    fragments : FragmentBuffer
        From :func:`renderlab.visibility.abuffer.abuffer`, built with the per-face opacity
        of ``materials`` (or None when every material is opaque).
    geometry : Geometry
    camera : CameraModel
    materials : MaterialTable
        ``opacity`` (nm,) per material, indexed by ``geometry.face_material``.
    lights : LightTable
    specular : {"phong", "blinn"}
    shade_method : str or callable
        A shading method's name in :data:`renderlab.registry.SHADING` or a function with
        a shading method's signature.
    stats : dict, optional
        Filled with ``composite_layers`` (L, the most fragments any sample walks),
        ``samples_composited`` (walked (fragment, sample) pairs) and the shading method's
        own counters; with exact coverage also ``exact_pixels`` (pixels whose weights were
        scaled), ``exact_fragments_sample_share`` (overlapped by too many nearer fragments,
        left at their sample share) and ``exact_fragments_lost`` (a visible area but no
        walked sample).

    Returns
    -------
    rgb : (H, W, 3) float32
        Premultiplied linear RGB averaged over the samples (uncovered samples add 0).
    alpha : (H, W) float32
        Accumulated coverage times opacity, averaged over the samples.
    """
    from renderlab.registry import SHADING

    shade = SHADING[shade_method] if isinstance(shade_method, str) else shade_method
    lists = _lists_of(fragments)
    face_alpha = _face_alpha(lists, geometry, materials)
    tris = lists.tris
    tri_alpha = face_alpha[tris.face] if len(tris) else np.empty(0)
    leased: list = []

    def take(shape, dtype):
        a = POOL.take(shape, dtype)
        leased.append(a)
        return a

    try:  # every leased buffer stays inside this call: back to the pool at its end
        rgb, alpha = _composite_layers(fragments, lists, tri_alpha, geometry, camera,
                                       materials, lights, specular, shade, stats, take)
    finally:
        POOL.give(*leased)
    return rgb, alpha


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
