"""Image error metrics between a renderlab image and its reference.

All take linear RGB ``(H, W, 3)`` float arrays (``test`` first, ``reference`` second, as
``metric(test, ref)``) and an optional ``(H, W)`` bool ``mask`` of the pixels to count.
FLIP's LDR mode and SSIM see sRGB-encoded images clamped to [0, 1] (what a viewer sees);
the others work on linear values.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rmse", "relmse", "psnr", "ssim", "flip", "max_abs_error", "image_metrics",
           "abs_error_percentiles", "PERCENTILES", "RELMSE_EPS"]

#: The percentiles of the per-pixel absolute error that compare reports (p50, p95, p99).
PERCENTILES = (50, 95, 99)

#: pbrt's relative MSE adds this to ref^2 so that black reference pixels do not explode.
RELMSE_EPS = 1e-2


def _pair(test, ref, mask):
    a, b = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    if a.shape != b.shape:
        raise ValueError(f"image shapes differ: {a.shape} vs {b.shape}")
    if mask is not None:
        m = np.asarray(mask, bool)
        if m.shape != a.shape[:2]:
            raise ValueError(f"mask shape {m.shape} does not match image {a.shape[:2]}")
        a, b = a[m], b[m]
    return a, b


def rmse(test, ref, mask=None) -> float:
    """Root of the mean squared difference over pixels and channels."""
    a, b = _pair(test, ref, mask)
    return float(np.sqrt(np.mean((a - b) ** 2))) if a.size else float("nan")


def relmse(test, ref, mask=None) -> float:
    """pbrt's relative MSE: ``mean((a - b)^2 / (b^2 + 1e-2))``."""
    a, b = _pair(test, ref, mask)
    return float(np.mean((a - b) ** 2 / (b * b + RELMSE_EPS))) if a.size else float("nan")


def psnr(test, ref, mask=None, data_range: float = 1.0) -> float:
    """``10 log10(data_range^2 / MSE)`` in dB; inf for identical images."""
    a, b = _pair(test, ref, mask)
    mse = float(np.mean((a - b) ** 2))
    return float("inf") if mse == 0 else float(10.0 * np.log10(data_range ** 2 / mse))


def max_abs_error(test, ref, mask=None) -> float:
    """Largest absolute per-channel difference."""
    a, b = _pair(test, ref, mask)
    return float(np.max(np.abs(a - b))) if a.size else float("nan")


def abs_error_percentiles(test, ref, mask=None) -> dict:
    """``p50_abs_error``, ``p95_abs_error``, ``p99_abs_error``: percentiles (numpy's
    linear interpolation) of the per-pixel absolute error, the mean over the channels of
    ``|test - ref|`` (what ``error.png`` shows). NaN when no pixel is counted."""
    a, b = _pair(test, ref, mask)
    err = np.mean(np.abs(a - b), -1).ravel()
    if not err.size:
        return {f"p{q}_abs_error": float("nan") for q in PERCENTILES}
    vals = np.percentile(err, PERCENTILES)
    return {f"p{q}_abs_error": float(v) for q, v in zip(PERCENTILES, vals)}


def _srgb(img):
    from renderlab.color.srgb import linear_to_srgb

    return np.asarray(linear_to_srgb(np.asarray(img, np.float64)), np.float32)


def ssim(test, ref, data_range: float = 1.0, srgb: bool = True) -> float:
    """Mean SSIM with Wang et al.'s settings (11x11 Gaussian window, sigma 1.5).

    ``srgb`` encodes both images first (clamped to [0, 1]); ``data_range`` is explicit
    because float images have no implied range. Images smaller than 7 pixels a side use
    the largest odd window that fits.
    """
    from skimage.metrics import structural_similarity

    a, b = (np.asarray(test, np.float64), np.asarray(ref, np.float64))
    if srgb:
        a, b = _srgb(a).astype(np.float64), _srgb(b).astype(np.float64)
    side = min(a.shape[:2])
    kw = {}
    if side < 7:
        kw["win_size"] = side if side % 2 else side - 1
    return float(structural_similarity(a, b, data_range=data_range, channel_axis=-1,
                                       gaussian_weights=True, sigma=1.5,
                                       use_sample_covariance=False, **kw))


def flip(test, ref, return_map: bool = False):
    """NVIDIA FLIP (LDR) between the sRGB encodings; 0 for identical images.

    Returns the mean error, and with ``return_map`` also the ``(H, W)`` error map.
    """
    import flip_evaluator

    emap, mean, _ = flip_evaluator.evaluate(_srgb(ref), _srgb(test), "LDR", inputsRGB=True,
                                            applyMagma=False)
    emap = np.asarray(emap, np.float32)
    if emap.ndim == 3:
        emap = emap[..., 0]
    return (float(mean), emap) if return_map else float(mean)


def image_metrics(test, ref, mask=None, data_range: float = 1.0) -> dict:
    """All of the above as a dict (SSIM and FLIP over the whole image, ignoring ``mask``)."""
    return {"rmse": rmse(test, ref, mask), "relmse": relmse(test, ref, mask),
            "psnr": psnr(test, ref, mask, data_range),
            "max_abs_error": max_abs_error(test, ref, mask),
            "ssim": ssim(test, ref, data_range), "flip": flip(test, ref),
            "pixels": int(np.size(test) // 3 if mask is None else np.count_nonzero(mask))}
