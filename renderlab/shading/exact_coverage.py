"""Compositing with exact coverage (``render.coverage: exact``): the samples decide which
fragment hides which, the fragments' clipped areas decide how much each one counts.

With sample coverage a fragment of a pixel counts ``(sum over its samples of T_s a) / S``:
an edge crossing an 8 x 8 grid is counted in whole columns. With exact coverage each
fragment ``k`` of a pixel's list (front to back by centre depth, the list's order) counts
its exact visible share

    e_k = a_k * integral over P_k of  prod_{l < k} (1 - a_l [x in P_l])  dx
        = a_k * sum over subsets H of the fragments before k that overlap P_k of
              prod_{l in H} (-a_l) * area(P_k  cut by every triangle of H)

where ``P_k`` is its triangle clipped to the pixel (:mod:`renderlab.raster.pixel_area`),
``a`` the opacities and ``[x in P_l]`` 1 inside ``P_l``: the part of ``k`` that no nearer
fragment covers counts whole, the part behind a nearer one is attenuated by its
transmittance (removed behind an opaque one). Every term is a convex polygon's area, cut
by the same Sutherland-Hodgman step, so for opaque fragments the shares add up to the
area of their union, exactly: a silhouette pixel's alpha is the covered fraction, two
triangles sharing an edge across a pixel add up to 1, and a nearer surface's edge over a
farther one splits the pixel by its exact area.

A fragment that covers no sample (mask 0) is in no sample's walk: it is shaded once, at
the mean of its clipped polygon's corners (:func:`between_points`; a sample outside the
triangle would extrapolate its vertex attributes, far outside for a sliver), and added
with its share. Every other fragment's colour stays the one the samples give (its shaded
colours averaged with their compositing weights, :mod:`renderlab.shading.composite`); only
the weights are scaled, by ``e_k S / (sum over s of w_ks)``. A pixel whose fragments all
cover it wholly (every mask full, every area 1) keeps its sample weights untouched: the
samples are exact there, so interior pixels are bit for bit the image of
``coverage: samples``.

What the masks still decide: which fragments a pixel has (a triangle hidden at every
sample it covers by nearer opaque ones has no fragment, and its area beyond them is
lost), and the depth order, one per pixel (the list's centre depths:
surfaces that cross inside a pixel are ordered as at its centre). A fragment overlapped by
more than :data:`MAX_HIDERS` nearer ones keeps its sample share (one between the samples,
none).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.pixel_area import (MAX_VERTICES, clip_by_triangle, pixel_area,
                                         polygon_area)
from renderlab.tolerances import TOL

__all__ = ["exact_weights", "between_points", "MAX_HIDERS"]

#: Nearer overlapping fragments the inclusion-exclusion takes (2^8 terms at most).
MAX_HIDERS = 8
_OVERLAP = TOL.coverage_overlap


@njit(cache=True)
def _slot_of(frag_tri, ps, pe, t):
    """Index in the pixel's list ``ps..pe`` of triangle ``t`` (a triangle meets a pixel
    once)."""
    for k in range(ps, pe):
        if frag_tri[k] == t:
            return k - ps
    return -1


@njit(cache=True)
def _share(xy, frag_tri, ps, a, i, j, alpha, hid, sub_x, sub_y, sub_n, px, py, qx, qy):
    """``e_k / a_k`` of fragment ``a`` of the list at ``ps`` (the module's sum), or -1 when
    more than MAX_HIDERS nearer fragments overlap it. ``hid`` (MAX_HIDERS,) int64 and
    ``sub_*`` (2^MAX_HIDERS, ...) scratch: the polygon of each subset."""
    t = frag_tri[ps + a]
    area, n = pixel_area(xy, t, i, j, px, py, qx, qy)
    if area <= 0.0:
        return 0.0
    h = 0
    for b in range(a):
        # the overlap of P_a with fragment b's triangle
        for v in range(n):
            sub_x[0, v], sub_y[0, v] = px[v], py[v]
        m = clip_by_triangle(sub_x[0], sub_y[0], n, xy, frag_tri[ps + b], i, j, qx, qy)
        if polygon_area(sub_x[0], sub_y[0], m) > _OVERLAP:
            if h == MAX_HIDERS:
                return -1.0
            hid[h] = b
            h += 1
    total = area
    for v in range(n):
        sub_x[0, v], sub_y[0, v] = px[v], py[v]
    sub_n[0] = n
    for mask in range(1, 1 << h):
        top = 0
        while (mask >> (top + 1)) != 0:
            top += 1
        parent = mask ^ (1 << top)
        m = sub_n[parent]
        for v in range(m):
            sub_x[mask, v], sub_y[mask, v] = sub_x[parent, v], sub_y[parent, v]
        if m > 0:
            m = clip_by_triangle(sub_x[mask], sub_y[mask], m, xy, frag_tri[ps + hid[top]],
                                 i, j, qx, qy)
        sub_n[mask] = m
        if m == 0:
            continue
        term = polygon_area(sub_x[mask], sub_y[mask], m)
        for b in range(h):
            if (mask >> b) & 1:
                term *= -alpha[frag_tri[ps + hid[b]]]
        total += term
    return max(0.0, min(area, total))


@njit(cache=True, parallel=True)
def exact_weights(pixel_start, frag_tri, frag_mask, frag_area, xy, tri_alpha, full_mask,
                  width, height, ids, weight, share, counts):
    """Scale the compositing weights of every edge pixel to exact coverage, in place.

    Parameters
    ----------
    pixel_start, frag_tri, frag_mask : FragmentLists' CSR arrays
    frag_area : (n,) float64
        Each fragment's clipped area (:func:`renderlab.raster.pixel_area.fragment_areas`).
    xy : (m, 3, 2) float64
        The screen triangles' raster corners.
    tri_alpha : (m,) float64
        Opacity of each triangle, in [0, 1].
    full_mask : uint64
        The mask of all S samples.
    width, height : int
    ids, weight : (L, H, W, S) int32 / float64
        :func:`renderlab.shading.composite.layer_ids`; ``weight`` is scaled.
    share : (n,) float64
        Out (zeros in): the exact share ``e_k`` of each fragment that covers no sample
        (mask 0, so in no layer), for :func:`between_points`.
    counts : (H, 3) int64
        Out, per row: pixels scaled, fragments that kept their sample share (too many
        overlapping nearer ones), fragments with a visible share but no walked sample
        (their share is lost).
    """
    L = ids.shape[0]
    S = ids.shape[3]
    nsub = 1 << MAX_HIDERS
    for i in prange(height):
        px = np.empty(MAX_VERTICES)
        py = np.empty(MAX_VERTICES)
        qx = np.empty(MAX_VERTICES)
        qy = np.empty(MAX_VERTICES)
        sub_x = np.empty((nsub, MAX_VERTICES))
        sub_y = np.empty((nsub, MAX_VERTICES))
        sub_n = np.empty(nsub, np.int64)
        hid = np.empty(MAX_HIDERS, np.int64)
        walked = np.zeros(64)
        factor = np.ones(64)
        c0 = c1 = c2 = 0
        for j in range(width):
            p = i * width + j
            ps, pe = pixel_start[p], pixel_start[p + 1]
            n = pe - ps
            whole = True
            for k in range(ps, pe):
                whole = whole and frag_mask[k] == full_mask and frag_area[k] == 1.0
            if n == 0 or whole:
                continue
            if walked.shape[0] < n:
                walked = np.zeros(n)
                factor = np.ones(n)
            walked[:n] = 0.0
            for lay in range(L):
                for s in range(S):
                    t = ids[lay, i, j, s]
                    if t >= 0:
                        walked[_slot_of(frag_tri, ps, pe, t)] += weight[lay, i, j, s]
            for a in range(n):
                e = _share(xy, frag_tri, ps, a, i, j, tri_alpha, hid, sub_x, sub_y, sub_n,
                           px, py, qx, qy)
                if frag_mask[ps + a] == 0:
                    share[ps + a] = tri_alpha[frag_tri[ps + a]] * max(e, 0.0)
                elif e < 0.0:
                    factor[a] = 1.0
                    c1 += 1
                elif walked[a] > 0.0:
                    factor[a] = tri_alpha[frag_tri[ps + a]] * e * S / walked[a]
                else:
                    factor[a] = 0.0
                    c2 += e * tri_alpha[frag_tri[ps + a]] > 0.0
            for lay in range(L):
                for s in range(S):
                    t = ids[lay, i, j, s]
                    if t >= 0:
                        weight[lay, i, j, s] *= factor[_slot_of(frag_tri, ps, pe, t)]
            c0 += 1
        counts[i, 0], counts[i, 1], counts[i, 2] = c0, c1, c2


@njit(cache=True)
def between_points(pixel_start, frag_tri, share, xy, width, pixel, tri, w, px, py):
    """The fragments with a share but no sample (``share`` > 0, from
    :func:`exact_weights`): their pixel ``i*W + j``, triangle, share, and the point to shade
    them at, the mean of their clipped polygon's corners (inside it: it is convex). The
    outputs have room for them all; returns how many were written."""
    cx = np.empty(MAX_VERTICES)
    cy = np.empty(MAX_VERTICES)
    qx = np.empty(MAX_VERTICES)
    qy = np.empty(MAX_VERTICES)
    n = 0
    for p in range(pixel_start.shape[0] - 1):
        i = p // width
        j = p - i * width
        for k in range(pixel_start[p], pixel_start[p + 1]):
            if share[k] <= 0.0:
                continue
            t = frag_tri[k]
            m = pixel_area(xy, t, i, j, cx, cy, qx, qy)[1]
            sx = 0.0
            sy = 0.0
            for v in range(m):
                sx += cx[v]
                sy += cy[v]
            pixel[n] = p
            tri[n] = t
            w[n] = share[k]
            px[n] = j + sx / max(m, 1)
            py[n] = i + sy / max(m, 1)
            n += 1
    return n


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
