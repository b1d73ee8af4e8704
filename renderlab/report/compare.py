"""Compare one renderlab result with its Mitsuba reference: numbers and pictures.

Writes into ``out_dir``: ``metrics.json``, ``error.png`` (per-pixel mean absolute error,
matplotlib's ``magma`` colormap from 0 to the largest error) and ``side_by_side.png``
(renderlab | reference | error). Every file is written atomically.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from renderlab.io.atomic import atomic_path
from renderlab.metrics.image import abs_error_percentiles, image_metrics
from renderlab.metrics.visibility import visibility_metrics

__all__ = ["compare", "error_heatmap"]

_GAP = 2  # white pixels between the panels of the side-by-side image


def _clean(value):
    """JSON-safe: numpy scalars to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def error_heatmap(test, ref, vmax: float | None = None):
    """Per-pixel mean absolute error and its colour image.

    Parameters
    ----------
    test, ref : (H, W, 3) float
    vmax : float, optional
        Error mapped to the top of the colormap (default: the largest error).

    Returns
    -------
    error : (H, W) float64
    rgb : (H, W, 3) float32 in [0, 1]
    vmax : float
    """
    from matplotlib import colormaps

    err = np.mean(np.abs(np.asarray(test, np.float64) - np.asarray(ref, np.float64)), -1)
    top = float(vmax if vmax is not None else max(float(err.max(initial=0.0)), 1e-12))
    rgb = colormaps["magma"](np.clip(err / top, 0, 1))[..., :3].astype(np.float32)
    return err, rgb, top


def _save_png(path: Path, rgb) -> None:
    from matplotlib.image import imsave

    with atomic_path(path) as tmp:
        imsave(tmp, np.clip(np.asarray(rgb, np.float32), 0, 1), format="png")


def compare(result_image, result_object_id, result_depth, reference, out_dir,
            data_range: float = 1.0) -> dict:
    """Score a renderlab image against a reference and write the report files.

    Parameters
    ----------
    result_image : (H, W, 3) float
        renderlab's linear RGB, background composited.
    result_object_id : (H, W) int
        Visible object per pixel (-1 background), e.g. from the FragmentBuffer.
    result_depth : (H, W) float
        Depth along the camera's forward axis (inf / nan where nothing is visible).
    reference : str, Path or renderlab.reference.cache.ReferenceImages
        A reference folder or a loaded reference.
    out_dir : str or Path
    data_range : float
        For PSNR and SSIM.

    Returns
    -------
    dict
        What ``metrics.json`` holds: ``image`` (all pixels), ``image_no_terminator``
        (excluding shadow-terminator pixels, see ``metrics.visibility.terminator_mask``),
        ``visibility``, ``reference`` (hash, kind, variant, spp, ``noise_rmse``: the RMS of
        the reference's standard error, the floor below which an RMSE means nothing),
        ``files``. Non-finite numbers become null.
    """
    from renderlab.color.srgb import linear_to_srgb
    from renderlab.reference.cache import ReferenceImages, load_reference

    ref = reference if isinstance(reference, ReferenceImages) else load_reference(reference)
    img = np.asarray(result_image, np.float64)
    if img.shape != ref.rgb.shape:
        raise ValueError(f"result image {img.shape} and reference {ref.rgb.shape} differ in size")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keep = ~np.asarray(ref.terminator, bool)
    err, heat, vmax = error_heatmap(img, ref.rgb)
    metrics = {
        "image": image_metrics(img, ref.rgb, data_range=data_range)
        | abs_error_percentiles(img, ref.rgb),
        "image_no_terminator": {**image_metrics(img, ref.rgb, keep, data_range),
                                **abs_error_percentiles(img, ref.rgb, keep),
                                "terminator_pixels": int((~keep).sum())},
        "visibility": visibility_metrics(result_object_id, ref.object_id, result_depth,
                                         ref.depth),
        "reference": {k: ref.meta.get(k) for k in ("hash", "kind", "variant", "spp", "name")}
        | {"noise_rmse": float(np.sqrt(np.mean(np.asarray(ref.stderr, np.float64) ** 2))),
           "path": str(ref.path) if ref.path else None},
        "heatmap_vmax": vmax,
        "files": {"metrics": "metrics.json", "error": "error.png",
                  "side_by_side": "side_by_side.png"},
    }
    _save_png(out / "error.png", heat)
    h = img.shape[0]
    gap = np.ones((h, _GAP, 3), np.float32)
    panels = [linear_to_srgb(img), gap, linear_to_srgb(ref.rgb), gap, heat]
    _save_png(out / "side_by_side.png", np.concatenate(panels, axis=1))
    metrics = _clean(metrics)
    with atomic_path(out / "metrics.json") as tmp:
        Path(tmp).write_text(json.dumps(metrics, indent=2, allow_nan=False))
    return metrics
