"""Per-pixel resolve: coverage alpha, background, nearest depth, visible object id."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["resolve"]


@njit(cache=True, parallel=True)
def _resolve(prim, depth, rgb, face_object, bg, given_alpha, use_given, image, alpha, zmin,
             obj):
    h, w, s = prim.shape
    for i in prange(h):
        for j in range(w):
            covered = 0
            z = np.inf
            for k in range(s):
                if prim[i, j, k] >= 0:
                    covered += 1
                    if depth[i, j, k] < z:
                        z = depth[i, j, k]
            a = covered / s
            if use_given:
                a = given_alpha[i, j]
            alpha[i, j] = a
            zmin[i, j] = z
            first = prim[i, j, 0]
            obj[i, j] = face_object[first] if first >= 0 else -1
            for c in range(3):
                image[i, j, c] = rgb[i, j, c] + (1.0 - a) * bg[c]


def resolve(fragments, rgb: np.ndarray, face_object: np.ndarray, background, alpha=None):
    """Composite shaded samples over the background and summarize each pixel.

    Parameters
    ----------
    fragments : FragmentBuffer
        ``prim`` and ``depth`` (H, W, S).
    rgb : (H, W, 3) float32
        Shaded colour averaged over samples, uncovered samples contributing 0.
    face_object : (nf,) int32
    background : (3,) float
    alpha : (H, W) float, optional
        Opacity-weighted coverage from the A-buffer's compositing; default: the fraction of
        covered samples.

    Returns
    -------
    image : (H, W, 3) float32
        ``rgb + (1 - alpha) * background``.
    alpha : (H, W) float32
        ``alpha`` if given, else the covered fraction of the samples.
    depth : (H, W) float32
        Nearest depth over the samples; +inf where none is covered.
    object_id : (H, W) int32
        Object seen by the first sample; -1 for background.
    """
    h, w, _ = fragments.prim.shape
    image = np.empty((h, w, 3), np.float32)
    alpha_out = np.empty((h, w), np.float32)
    depth = np.empty((h, w), np.float32)
    obj = np.empty((h, w), np.int32)
    given = np.zeros((1, 1), np.float32) if alpha is None else np.ascontiguousarray(alpha, np.float32)
    _resolve(fragments.prim, fragments.depth, np.ascontiguousarray(rgb, np.float32),
             np.ascontiguousarray(face_object, np.int32),
             np.asarray(background, np.float32), given, alpha is not None, image, alpha_out,
             depth, obj)
    return image, alpha_out, depth, obj
