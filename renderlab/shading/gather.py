"""Per-sample intensities from lit corners: the gather step of flat and Gouraud shading.

Both methods light a small table of points once (polygon centroids, or the vertices the
visible faces use) and then give every covered sample an intensity from its face's rows of
that table: flat shading one row per face, taken as it is; Gouraud three rows, one per
corner, mixed with the sample's barycentrics. Pixels average their S samples; uncovered
samples add 0.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .illumination import KERNEL

__all__ = ["gather_corners"]


@njit(parallel=True, **KERNEL)
def gather_corners(prim, bary, corner, table, out):
    """Write each pixel's mean sample intensity.

    Parameters
    ----------
    prim : (h, w, S) int32
        Face per sample, -1 where uncovered.
    bary : (h, w, S, 2) float32
        Barycentrics (b1, b2) of each sample (read only when ``corner`` has 3 columns).
    corner : (nf, 1) or (nf, 3) int32
        Rows of ``table`` per face: one (the face's constant intensity) or one per corner,
        interpolated as ``I0 + b1 (I1 - I0) + b2 (I2 - I0)``. Rows of faces no sample
        shows are not read.
    table : (n, 3) float64
        Lit intensities.
    out : (h, w, 3) float32
        The image, written.
    """
    h, w, ns = prim.shape
    inv = 1.0 / ns
    smooth = corner.shape[1] == 3
    for i in prange(h):
        # the current face's rows, cached: neighbouring samples share faces
        last = -1
        r0 = g0 = b0 = r1 = g1 = b1 = r2 = g2 = b2 = 0.0
        for j in range(w):
            r = 0.0
            g = 0.0
            b = 0.0
            for k in range(ns):
                f = prim[i, j, k]
                if f < 0:
                    continue
                if f != last:
                    last = f
                    u = np.uint32(f)  # unsigned indices skip negative-index wraparound
                    q0 = np.uint32(corner[u, 0])
                    r0, g0, b0 = table[q0, 0], table[q0, 1], table[q0, 2]
                    if smooth:
                        q1 = np.uint32(corner[u, 1])
                        q2 = np.uint32(corner[u, 2])
                        r1, g1, b1 = table[q1, 0] - r0, table[q1, 1] - g0, table[q1, 2] - b0
                        r2, g2, b2 = table[q2, 0] - r0, table[q2, 1] - g0, table[q2, 2] - b0
                if smooth:
                    c1 = np.float64(bary[i, j, k, 0])
                    c2 = np.float64(bary[i, j, k, 1])
                    # I0 + c1 (I1 - I0) + c2 (I2 - I0) = c0 I0 + c1 I1 + c2 I2
                    r += r0 + c1 * r1 + c2 * r2
                    g += g0 + c1 * g1 + c2 * g2
                    b += b0 + c1 * b1 + c2 * b2
                else:
                    r += r0
                    g += g0
                    b += b0
            out[i, j, 0] = r * inv
            out[i, j, 1] = g * inv
            out[i, j, 2] = b * inv


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
