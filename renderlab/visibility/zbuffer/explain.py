"""Depth-buffer figures: the depth image (normalized, with a colour bar) and depth
complexity, the fragments tested per pixel (section 5.1.2)."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image

__all__ = ["explain_part", "depth_complexity"]


def depth_complexity(ctx) -> np.ndarray:
    """(H, W) int64: depth tests per pixel (covering triangles summed over its samples).

    A separate pass run only by explain: the rasterizer's own coverage count
    (:func:`renderlab.raster.rasterize.coverage_counts`) over the same culled, clipped
    triangles the render drew, so its total is the render's ``samples_covered``.
    """
    from renderlab.raster.rasterize import coverage_counts
    from renderlab.raster.setup import prepare

    r = ctx.result
    tris = prepare(r.geometry, r.camera, r.record.get("front_mask"), r.plan.samples,
                   r.plan.sample_pattern)
    return coverage_counts(tris).sum(axis=2, dtype=np.int64)


def explain_part(ctx):
    """The two depth-buffer figures and their numbers.

    Returns
    -------
    figures : dict
        ``depth`` and ``depth_complexity``: (file name, PNG bytes).
    numbers : dict
        ``depth_near`` / ``depth_far`` (view depth range of covered pixels),
        ``fragments_tested`` (sum of the complexity map), ``samples_covered`` (the render's
        counter), ``max_depth_complexity``, ``mean_depth_complexity`` (over covered pixels).
    """
    r = ctx.result
    d = np.asarray(r.depth, np.float64)
    fin = np.isfinite(d)
    near = float(d[fin].min()) if fin.any() else 0.0
    far = float(d[fin].max()) if fin.any() else 1.0
    norm = np.where(fin, (d - near) / max(far - near, 1e-300), np.nan)
    h, w = d.shape
    size = (6, 6 * h / w + 0.8)
    fig, (ax,) = new_figure(*size)
    im = show_image(ax, norm, f"depth, normalized: 0 = {near:.4g}, 1 = {far:.4g} "
                              f"(background blank)", cmap="viridis", vmin=0, vmax=1)
    fig.colorbar(im, ax=ax, shrink=0.8, label="(depth - near) / (far - near)")
    depth_png = png_bytes(fig)

    dc = depth_complexity(ctx)
    fig, (ax,) = new_figure(*size)
    im = show_image(ax, dc, f"depth complexity: {int(dc.sum())} fragments tested "
                            f"({r.plan.samples} sample(s)/pixel)", cmap="magma",
                    vmin=0, vmax=max(1, int(dc.max())))
    fig.colorbar(im, ax=ax, shrink=0.8, label="depth tests per pixel")
    dc_png = png_bytes(fig)
    covered = dc > 0
    numbers = {"depth_near": near, "depth_far": far, "fragments_tested": int(dc.sum()),
               "samples_covered": r.fragments.stats.get("samples_covered"),
               "max_depth_complexity": int(dc.max()) if dc.size else 0,
               "mean_depth_complexity": float(dc[covered].mean()) if covered.any() else 0.0}
    return {"depth": ("zbuffer_depth.png", depth_png),
            "depth_complexity": ("zbuffer_depth_complexity.png", dc_png)}, numbers
