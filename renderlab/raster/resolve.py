"""Per-pixel resolve: coverage alpha, background, nearest depth, visible object id."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for

__all__ = ["resolve", "nonfinite_counts"]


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
    with threads_for(fragments.prim.size):
        _resolve(fragments.prim, fragments.depth, np.ascontiguousarray(rgb, np.float32),
                 np.ascontiguousarray(face_object, np.int32),
                 np.asarray(background, np.float32), given, alpha is not None, image,
                 alpha_out, depth, obj)
    return image, alpha_out, depth, obj


@njit(cache=True, parallel=True)
def _nonfinite(image, alpha, depth, obj):
    n = alpha.shape[0]
    bad = 0
    bad_depth = 0
    for p in prange(n):
        rgb_ok = (np.isfinite(image[p, 0]) and np.isfinite(image[p, 1])
                  and np.isfinite(image[p, 2]))
        bad += (not rgb_ok) + (not np.isfinite(alpha[p]))
        z = depth[p]
        bad_depth += np.isnan(z) or (obj[p] >= 0 and not np.isfinite(z))
    return bad, bad_depth


def nonfinite_counts(image, alpha, depth, object_id):
    """What the pipeline's output guard counts, in one pass over the pixels.

    Parameters
    ----------
    image : (H, W, 3) float
    alpha, depth : (H, W) float
    object_id : (H, W) int

    Returns
    -------
    bad : int
        Pixels with a non-finite colour channel plus pixels with a non-finite alpha.
    bad_depth : int
        Pixels whose depth is NaN, or non-finite where an object is seen (background
        depth is +inf by convention).
    """
    n = int(np.prod(np.shape(alpha)))
    if n == 0:
        return 0, 0
    image = np.ascontiguousarray(image).reshape(n, 3)
    with threads_for(n):
        bad, bad_depth = _nonfinite(image, np.ascontiguousarray(alpha).reshape(n),
                                    np.ascontiguousarray(depth).reshape(n),
                                    np.ascontiguousarray(object_id).reshape(n))
    return int(bad), int(bad_depth)


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
