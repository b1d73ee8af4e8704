"""A surface's own light added to its shaded pixels, in one pass over the samples.

Each pixel gains the mean over its S samples of the emission of the material each covered
sample sees (uncovered samples add 0), the same box filter the shading methods use for
their colour.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for

__all__ = ["add_emission"]


@njit(cache=True, parallel=True)
def _add_emission(rgb, prim, face_material, emission, out):
    """float64 per pixel as the numpy expression ``rgb + own.mean(axis=2)`` sums (samples
    in order, then one division), without its (H, W, S, 3) float64 buffer. ``out`` may be
    ``rgb``."""
    h, w, s = prim.shape
    for i in prange(h):
        for j in range(w):
            e0 = 0.0
            e1 = 0.0
            e2 = 0.0
            for k in range(s):
                f = prim[i, j, k]
                if f >= 0:
                    m = face_material[f]
                    e0 += emission[m, 0]
                    e1 += emission[m, 1]
                    e2 += emission[m, 2]
                else:
                    e0 += 0.0
                    e1 += 0.0
                    e2 += 0.0
            out[i, j, 0] = np.float64(rgb[i, j, 0]) + e0 / s
            out[i, j, 1] = np.float64(rgb[i, j, 1]) + e1 / s
            out[i, j, 2] = np.float64(rgb[i, j, 2]) + e2 / s


def add_emission(rgb, prim, face_material, emission, *, in_place: bool = False) -> np.ndarray:
    """Shaded pixels plus the emission their samples see.

    Parameters
    ----------
    rgb : (H, W, 3) float
        Shaded colour, the mean over each pixel's samples.
    prim : (H, W, S) int32
        Visible face per sample, -1 for none.
    face_material : (nf,) int
    emission : (nm, 3) float64
    in_place : bool
        Write over ``rgb`` (when it is a C-contiguous float32 array that owns its memory)
        instead of a new array.

    Returns
    -------
    (H, W, 3) float32
    """
    h, w, _ = prim.shape
    if not (in_place and isinstance(rgb, np.ndarray) and rgb.dtype == np.float32
            and rgb.shape == (h, w, 3) and rgb.flags.c_contiguous and rgb.flags.writeable
            and rgb.flags.owndata):
        rgb, out = np.ascontiguousarray(rgb).reshape(h, w, 3), np.empty((h, w, 3), np.float32)
    else:
        out = rgb
    with threads_for(prim.size):
        _add_emission(rgb, np.ascontiguousarray(prim, np.int32),
                      np.ascontiguousarray(face_material, np.int32),
                      np.ascontiguousarray(emission, np.float64), out)
    return out


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
