"""Per-pixel resolve: coverage alpha, background, nearest depth, visible object id.

One compiled pass over the samples writes all four per-pixel images and counts what the
pipeline's output guard counts (:func:`nonfinite_counts`), so the guard needs no pass of
its own; the colour can be written over the shading stage's own buffer (``out``), which
saves a fresh (H, W, 3) allocation per render (first-touch page faults on large images);
the other three come from :data:`renderlab.scratch.POOL` (``lend``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for
from renderlab.scratch import POOL

__all__ = ["resolve", "resolve_frame", "Resolved", "nonfinite_counts"]


@njit(cache=True, parallel=True)
def _resolve(prim, depth, rgb, face_object, bg, given_alpha, use_given, image, alpha, zmin,
             obj, bad):
    """``bad`` (H, 2) int64 receives each row's guard counts (colour + alpha, depth).
    ``image`` may be ``rgb``: each pixel is read before it is written."""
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
        # the guard over the row just written (still in cache), on the stored float32
        # values; x * 0 is 0 for finite x and NaN for +-inf and NaN
        n_bad = 0
        n_bad_depth = 0
        for j in range(w):
            x = image[i, j, 0] * 0 + image[i, j, 1] * 0 + image[i, j, 2] * 0
            n_bad += (x != 0) + (alpha[i, j] * 0 != 0)
            z32 = zmin[i, j]
            n_bad_depth += (z32 != z32) | ((obj[i, j] >= 0) & (z32 * 0 != 0))
        bad[i, 0] = n_bad
        bad[i, 1] = n_bad_depth


class Resolved(NamedTuple):
    """The per-pixel images of :func:`resolve_frame` and the output guard's counts."""

    #: (H, W, 3) float32 ``rgb + (1 - alpha) * background``.
    image: np.ndarray
    #: (H, W) float32 the given alpha, else the covered fraction of the samples.
    alpha: np.ndarray
    #: (H, W) float32 nearest depth over the samples; +inf where none is covered.
    depth: np.ndarray
    #: (H, W) int32 object seen by the first sample; -1 for background.
    object_id: np.ndarray
    #: Pixels with a non-finite colour channel plus pixels with a non-finite alpha.
    bad: int
    #: Pixels whose depth is NaN, or non-finite where an object is seen.
    bad_depth: int


def _writable_over(rgb, h, w) -> bool:
    return (isinstance(rgb, np.ndarray) and rgb.dtype == np.float32 and rgb.shape == (h, w, 3)
            and rgb.flags.c_contiguous and rgb.flags.writeable and rgb.flags.owndata)


def resolve_frame(fragments, rgb: np.ndarray, face_object: np.ndarray, background,
                  alpha=None, *, out: bool = False) -> Resolved:
    """Composite shaded samples over the background, summarize each pixel, count the
    non-finite ones, in one pass.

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
    out : bool
        The caller hands ``rgb`` over (nothing else holds it): the image is written over
        it when it is a writable C-contiguous (H, W, 3) float32 array owning its memory (not
        a view of another), else into a new one.

    Returns
    -------
    Resolved
        ``image, alpha, depth, object_id`` as :func:`resolve` returns them, and the
        counts of :func:`nonfinite_counts` over them.
    """
    h, w, _ = fragments.prim.shape
    rgb = np.ascontiguousarray(rgb, np.float32)
    image = rgb if out and _writable_over(rgb, h, w) else np.empty((h, w, 3), np.float32)
    # lent: they leave in the Result, and their pages come back warm once it is dropped
    alpha_out = POOL.lend((h, w), np.float32)
    depth = POOL.lend((h, w), np.float32)
    obj = POOL.lend((h, w), np.int32)
    bad = np.zeros((h, 2), np.int64)
    given = np.zeros((1, 1), np.float32) if alpha is None else np.ascontiguousarray(alpha, np.float32)
    with threads_for(fragments.prim.size):
        _resolve(fragments.prim, fragments.depth, rgb,
                 np.ascontiguousarray(face_object, np.int32),
                 np.asarray(background, np.float32), given, alpha is not None, image,
                 alpha_out, depth, obj, bad)
    n_bad, n_bad_depth = (int(x) for x in bad.sum(axis=0))
    return Resolved(image, alpha_out, depth, obj, n_bad, n_bad_depth)


def resolve(fragments, rgb: np.ndarray, face_object: np.ndarray, background, alpha=None):
    """Composite shaded samples over the background and summarize each pixel.

    Parameters
    ----------
    fragments : FragmentBuffer
        ``prim`` and ``depth`` (H, W, S).
    rgb : (H, W, 3) float32
        Shaded colour averaged over samples, uncovered samples contributing 0; left as it is.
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
    return resolve_frame(fragments, rgb, face_object, background, alpha)[:4]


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
