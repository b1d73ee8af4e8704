"""Image and visibility metrics against the Mitsuba references."""

from renderlab.metrics.image import (flip, image_metrics, max_abs_error, psnr, relmse, rmse,
                                     ssim)
from renderlab.metrics.visibility import silhouette_mask, terminator_mask, visibility_metrics

__all__ = ["rmse", "relmse", "psnr", "ssim", "flip", "max_abs_error", "image_metrics",
           "silhouette_mask", "visibility_metrics", "terminator_mask"]
