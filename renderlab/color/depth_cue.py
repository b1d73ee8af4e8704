"""Depth cueing: distant surfaces at a lower intensity, blended toward the background.

The course: "Depth cueing is applied by choosing maximum and minimum intensity (or color)
values and a range of distances over which the intensities are to vary." With
``render.depth_cue: {near, far, min, max}`` the intensity factor of a surface at view depth
d is::

    f(d) = max + (min - max) * clamp((d - near) / (far - near), 0, 1)

(``max`` at and in front of ``near``, ``min`` at and beyond ``far``, linear between), and
the surface colour c becomes ``f c + (1 - f) background``.

Depth is renderlab's depth everywhere: the distance along the camera's forward axis
(``Result.depth``, the nearest over a pixel's samples; +inf where nothing is hit). The
reference applies the same function to its pixel-centre depth (``reference/render.py``).

Partially covered pixels (alpha < 1: edges with several samples, transparent layers): the
composited pixel is ``S + (1 - alpha) bg`` with S the premultiplied surface part. Cueing
the surface colour S / alpha and compositing again gives
``f S + alpha (1 - f) bg + (1 - alpha) bg = bg + f (pixel - bg)``, so one expression serves
every pixel: the surface part is cued with the pixel's depth, the background share is
untouched, and a pixel with no surface (pixel == bg) stays the background whatever f is.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for

__all__ = ["depth_cue_factor", "apply_depth_cue", "cue_parameters"]


def cue_parameters(cue) -> tuple[float, float, float, float]:
    """``(near, far, min, max)`` of a ``DepthCue`` model or a mapping with those keys."""
    get = cue.get if isinstance(cue, dict) else (lambda k: getattr(cue, k))
    near, far, lo, hi = (float(get(k)) for k in ("near", "far", "min", "max"))
    if not far > near:
        raise ValueError(f"depth_cue far ({far}) must be greater than near ({near})")
    return near, far, lo, hi


def depth_cue_factor(depth, cue) -> np.ndarray:
    """The intensity factor f(d) per pixel, float64.

    Parameters
    ----------
    depth : (H, W) float
        View depth along the camera's forward axis; non-finite (background) gives ``min``
        (harmless: :func:`apply_depth_cue` leaves pure background unchanged).
    cue : DepthCue or dict
        ``near < far``, ``min``, ``max``.
    """
    near, far, lo, hi = cue_parameters(cue)
    d = np.asarray(depth, np.float64)
    t = np.clip((np.where(np.isnan(d), np.inf, d) - near) / (far - near), 0.0, 1.0)
    return hi + (lo - hi) * t


@njit(cache=True, parallel=True)
def _cue(image, depth, bg, near, far, lo, hi, out):
    """:func:`depth_cue_factor` and the blend per pixel in float64 scalars, the same
    operations in the same order as the numpy expressions (so the same float32 result)
    without their full-size float64 temporaries. ``out`` may be ``image``."""
    h, w = depth.shape
    span = far - near
    for i in prange(h):
        for j in range(w):
            d = np.float64(depth[i, j])
            if np.isnan(d):
                d = np.inf
            t = min(max((d - near) / span, 0.0), 1.0)
            f = hi + (lo - hi) * t
            for c in range(3):
                out[i, j, c] = bg[c] + f * (np.float64(image[i, j, c]) - bg[c])


def apply_depth_cue(image, depth, background, cue, *, out=None) -> np.ndarray:
    """Blend each pixel's surface part toward the background by its depth's factor.

    Parameters
    ----------
    image : (H, W, 3) float
        Linear RGB with the background already composited by coverage.
    depth : (H, W) float
        See :func:`depth_cue_factor`.
    background : (3,) float
    cue : DepthCue or dict
    out : (H, W, 3) float32, optional
        Where to write the result (``image`` itself: cued in place); default a new array.

    Returns
    -------
    (H, W, 3) float32
        ``background + f(depth) * (image - background)``, i.e. ``f c + (1 - f) background``
        for the surface colour c of a fully covered pixel.
    """
    near, far, lo, hi = cue_parameters(cue)
    depth = np.asarray(depth)
    h, w = depth.shape
    if out is None:
        out = np.empty((h, w, 3), np.float32)
    elif out.dtype != np.float32 or out.shape != (h, w, 3) or not out.flags.c_contiguous:
        raise ValueError("apply_depth_cue: out must be a C-contiguous (H, W, 3) float32 "
                         "array; pass none to get a new one")
    with threads_for(h * w):
        _cue(np.ascontiguousarray(image).reshape(h, w, 3), np.ascontiguousarray(depth),
             np.asarray(background, np.float64).reshape(3), near, far, lo, hi, out)
    return out


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
