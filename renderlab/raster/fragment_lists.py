"""Per-pixel fragment lists: the A-buffer's part of the visibility/shading seam.

A method that keeps every surface contributing to a pixel (the A-buffer) leaves its lists
in :attr:`renderlab.raster.fragments.FragmentBuffer.lists`; the shading stage walks them
front to back per sample (:func:`sample_order`) and composites
(:mod:`renderlab.shading.composite`). The lists are CSR arrays, not linked lists: compiled
code walks them faster and they need no allocator.

The per-triangle coefficient table ``coef`` (m, 16) holds the rasterizer's canonical edge
coefficients (A, B, ox, oy) of edges v1->v2, v2->v0, v0->v1, the NDC z of the three
corners and 1 / (2 area), so that :func:`sample_z` gives a fragment's depth at any sample
bitwise as the depth buffer computes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:  # raster.triangles builds FragmentBuffers, which refer to this module
    from renderlab.raster.triangles import TriangleList

__all__ = ["FragmentLists", "edge_values", "sample_z", "sample_order"]


@dataclass(frozen=True)
class FragmentLists:
    """Per-pixel fragment lists (CSR), sorted front to back by centre depth.

    Attributes
    ----------
    pixel_start : (H*W + 1,) int64
        Pixel ``p = i*W + j`` owns fragments ``pixel_start[p]:pixel_start[p+1]``.
    frag_tri : (n,) int32
        Index into ``tris`` (the screen triangle; a clipped face has several).
    frag_face : (n,) int32
        Original face (``Geometry.faces`` index).
    frag_z : (n,) float64
        NDC z of the triangle's plane at the pixel centre (sort key; smaller is nearer).
    frag_mask : (n,) uint64
        Bit ``s`` set where the triangle covers sample ``s`` (depth-buffer inside test).
    tris : TriangleList
        The culled, clipped screen triangles the fragments refer to.
    coef : (m, 16) float64
        Per triangle: canonical edge coefficients (A, B, ox, oy) x 3, NDC z of the corners,
        1 / (2 area) (the layout in the module docstring).
    flags : (m,) int8
        Bits 0-2: top-left flag of each edge; bit 3: drawable (non-zero area).
    opacity : (nf,) float64 or None
        Per-face opacity the lists were pruned with; None: every face opaque.
    width, height, samples : int
    frag_area : (n,) float64 or None
        ``render.coverage: exact``: the area of each fragment's triangle inside its pixel
        (:mod:`renderlab.raster.pixel_area`), which the compositing weighs it by
        (:mod:`renderlab.shading.exact_coverage`); None: coverage is the mask's samples.
    """

    pixel_start: np.ndarray
    frag_tri: np.ndarray
    frag_face: np.ndarray
    frag_z: np.ndarray
    frag_mask: np.ndarray
    tris: TriangleList
    coef: np.ndarray
    flags: np.ndarray
    opacity: np.ndarray | None
    width: int
    height: int
    samples: int
    frag_area: np.ndarray | None = None

    @property
    def n_fragments(self) -> int:
        return int(self.pixel_start[-1])

    def list_lengths(self) -> np.ndarray:
        """(H, W) int64: number of fragments in each pixel's list."""
        return np.diff(self.pixel_start).reshape(self.height, self.width)


@njit(cache=True)
def edge_values(coef, t, px, py):
    """The three edge values of triangle ``t`` at (px, py): the rasterizer's expressions."""
    e0 = coef[t, 0] * (py - coef[t, 3]) - coef[t, 1] * (px - coef[t, 2])
    e1 = coef[t, 4] * (py - coef[t, 7]) - coef[t, 5] * (px - coef[t, 6])
    e2 = coef[t, 8] * (py - coef[t, 11]) - coef[t, 9] * (px - coef[t, 10])
    return e0, e1, e2


@njit(cache=True)
def sample_z(coef, t, px, py):
    """NDC z of triangle ``t``'s plane at raster point (px, py), bitwise as the depth buffer."""
    e0, e1, e2 = edge_values(coef, t, px, py)
    return (e0 * coef[t, 12] + e1 * coef[t, 13] + e2 * coef[t, 14]) * coef[t, 15]


@njit(cache=True)
def sample_order(pixel_start, frag_tri, frag_mask, coef, p, s, px, py, zs, ts):
    """Fragments of pixel ``p`` covering sample ``s``, sorted by (z at the sample, tri).

    Writes them into ``zs``/``ts`` and returns how many."""
    n = 0
    for k in range(pixel_start[p], pixel_start[p + 1]):
        if (frag_mask[k] >> np.uint64(s)) & np.uint64(1):
            t = frag_tri[k]
            z = sample_z(coef, t, px, py)
            if not (z == z):
                continue  # the depth buffer never takes a NaN depth
            q = n - 1
            while q >= 0 and (zs[q] > z or (zs[q] == z and ts[q] > t)):
                zs[q + 1] = zs[q]
                ts[q + 1] = ts[q]
                q -= 1
            zs[q + 1] = z
            ts[q + 1] = t
            n += 1
    return n


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
