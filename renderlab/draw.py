"""Drawing helpers for ``renderlab explain``'s figures, both :mod:`renderlab.explain`'s and a
method package's own ``explain.py``: matplotlib's object API on Agg (no pyplot state, so
figures may be drawn off the main thread, e.g. by the lab page)."""

from __future__ import annotations

import io

import numpy as np

__all__ = ["new_figure", "png_bytes", "srgb_image", "projected_faces", "show_image",
           "scale_for"]


def new_figure(width_in: float, height_in: float, ncols: int = 1, nrows: int = 1):
    """A matplotlib Figure (Agg canvas) and its (nrows * ncols,) axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    return fig, axes


def png_bytes(fig, dpi: int = 100) -> bytes:
    """The figure as PNG bytes, trimmed to what is drawn (colour-bar labels included)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.05)
    return buf.getvalue()


def srgb_image(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) linear RGB to (H, W, 3) uint8 sRGB, the codes image.png holds."""
    from renderlab.io.images import srgb8

    return srgb8(np.ascontiguousarray(rgb, np.float32))


def show_image(ax, image, title: str | None = None, **kw):
    """Draw an (H, W[, 3]) image in raster coordinates (pixel (i, j) spans j..j+1, i..i+1)."""
    h, w = image.shape[:2]
    im = ax.imshow(image, extent=(0, w, h, 0), interpolation="nearest", **kw)
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=9)
    return im


def projected_faces(geometry, camera) -> tuple[np.ndarray, np.ndarray]:
    """Raster corners of every face and whether all three lie in front of the eye.

    Returns
    -------
    xy : (nf, 3, 2) float64
        Raster x, y of each corner (``CameraModel.to_raster``).
    ok : (nf,) bool
        All corners at positive depth (perspective) — the faces that can be drawn as
        outlines without clipping.
    """
    p = camera.to_raster(np.asarray(geometry.vertices, np.float64))
    f = np.asarray(geometry.faces, np.int64)
    xy = p[f][..., :2]
    ok = (p[f][..., 2] > 0).all(axis=1) if camera.perspective else np.ones(len(f), bool)
    ok &= np.isfinite(xy).all(axis=(1, 2))
    return xy, ok


def scale_for(width: int, height: int, target: int = 480) -> int:
    """Integer upscaling so the longer side is about ``target`` pixels (at least 1)."""
    return max(1, target // max(1, max(width, height)))
