"""Compare one renderlab result with its Mitsuba reference: numbers and pictures.

Writes into ``out_dir``: ``metrics.json``, ``error.png`` (per-pixel mean absolute error,
matplotlib's ``magma`` colormap from 0 to the largest error, one pixel per image pixel:
what the report flips over the render) and ``side_by_side.png`` (a titled figure:
renderlab | reference | error with its colour bar, each panel at the image's pixel size
or an integer zoom of it for small images). Every file is written atomically.
"""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np

from renderlab.io.atomic import atomic_path
from renderlab.metrics.image import abs_error_percentiles, image_metrics
from renderlab.metrics.visibility import visibility_metrics

__all__ = ["compare", "compare_result", "render_label", "error_heatmap", "method_metrics", "side_by_side", "side_by_side_figure",
           "panel_zoom", "ERROR_TITLE", "LAYOUT_KEY"]

#: The error panel's title in ``side_by_side.png``.
ERROR_TITLE = "|renderlab - reference| (linear RGB, mean of R, G, B)"

#: The PNG text chunk of ``side_by_side.png`` that records its layout (JSON: titles, zoom,
#: each panel's and the colour bar's box in pixels, top-left origin, x0 y0 x1 y1 exclusive).
LAYOUT_KEY = "renderlab:layout"

#: Per-method row keys (``method_metrics``); SSIM is a whole-image statistic only.
_METHOD_KEYS = ("rmse", "relmse", "psnr", "max_abs_error", "flip", "p50_abs_error",
                "p95_abs_error", "p99_abs_error")

# side_by_side.png geometry, in output pixels (the figure is drawn at 100 dpi)
_DPI = 100
_MARGIN = 10        # around the figure
_GAP = 14           # between panels
_TITLE_PT = 9       # title font size (points)
_LINE = 15          # title line height
_CBAR_GAP = 6       # error panel to colour bar
_CBAR_W = 14        # colour bar width
_CBAR_LABELS = 56   # room for the colour bar's tick labels
_MIN_SIDE = 128     # small images are zoomed until their shorter side reaches this ...
_MAX_SIDE = 640     # ... without the longer side passing this
_MAX_ZOOM = 8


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


def panel_zoom(height: int, width: int) -> int:
    """The integer zoom of a side-by-side panel.

    Parameters
    ----------
    height, width : int
        The image's size in pixels.

    Returns
    -------
    int
        1 for images of ordinary size; small ones are enlarged (nearest neighbour) until
        the shorter side reaches 128 pixels, at most 8x and without the longer side
        passing 640.
    """
    short, long_ = max(1, min(height, width)), max(1, height, width)
    want = -(-_MIN_SIDE // short)
    return int(max(1, min(_MAX_ZOOM, want, _MAX_SIDE // long_)))


def side_by_side_figure(render_srgb, reference_srgb, error_rgb, vmax: float, titles):
    """The titled three-panel figure of ``side_by_side.png`` and its layout.

    Parameters
    ----------
    render_srgb, reference_srgb : (H, W, 3) float in [0, 1]
        What a viewer sees (sRGB-encoded).
    error_rgb : (H, W, 3) float in [0, 1]
        The heatmap (``error_heatmap``), 0 .. ``vmax`` on ``magma``.
    vmax : float
        The error at the top of the colour bar.
    titles : sequence of 3 str
        The panels' titles, left to right (wrapped to the panel's width).

    Returns
    -------
    figure : matplotlib.figure.Figure
        The panels (``figimage``, one per panel, at the zoom), one title text above each
        (``figure.texts``) and the colour bar's axes (``figure.axes[0]``), magma from 0 to
        ``vmax``.
    layout : dict
        ``size`` [W, H], ``zoom``, ``titles``, ``panels`` (three [x0, y0, x1, y1] boxes),
        ``colorbar`` (its box), ``vmax``; pixels, top-left origin, x1 / y1 exclusive.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    images = [np.clip(np.asarray(a, np.float64), 0, 1) for a in
              (render_srgb, reference_srgb, error_rgb)]
    h, w = images[0].shape[:2]
    if any(a.shape != (h, w, 3) for a in images):
        raise ValueError("side_by_side: the three panels differ in size")
    titles = [str(t) for t in titles]
    if len(titles) != 3:
        raise ValueError(f"side_by_side: 3 titles needed, got {len(titles)}")
    z = panel_zoom(h, w)
    pw, ph = w * z, h * z
    chars = max(12, int(pw / (0.62 * _TITLE_PT * _DPI / 72)))  # ~ average glyph width
    wrapped = [textwrap.fill(t, chars) for t in titles]
    band = _LINE * max(t.count("\n") + 1 for t in wrapped) + 6
    top = _MARGIN + band
    xs = [_MARGIN + k * (pw + _GAP) for k in range(3)]
    cx0 = xs[2] + pw + _CBAR_GAP
    W = cx0 + _CBAR_W + _CBAR_LABELS
    H = top + ph + _MARGIN
    layout = {"size": [W, H], "zoom": z, "titles": titles, "vmax": float(vmax),
              "panels": [[x, top, x + pw, top + ph] for x in xs],
              "colorbar": [cx0, top, cx0 + _CBAR_W, top + ph]}

    fig = Figure(figsize=(W / _DPI, H / _DPI), dpi=_DPI, facecolor="white")
    for x, img, text in zip(xs, images, wrapped):
        big = np.repeat(np.repeat(img, z, axis=0), z, axis=1)
        pixels = np.clip(np.rint(big * 255), 0, 255).astype(np.uint8)
        fig.figimage(pixels, xo=x, yo=H - top - ph, origin="upper", resize=False)
        fig.text((x + pw / 2) / W, (H - top + 4) / H, text, ha="center", va="bottom",
                 fontsize=_TITLE_PT, linespacing=1.25)
    cax = fig.add_axes((cx0 / W, (H - top - ph) / H, _CBAR_W / W, ph / H))
    bar = fig.colorbar(ScalarMappable(Normalize(0.0, float(vmax)), cmap="magma"), cax=cax)
    bar.set_ticks(np.linspace(0.0, float(vmax), 5 if ph >= 120 else 2))
    bar.ax.tick_params(labelsize=7, length=3, pad=2)
    bar.ax.yaxis.set_major_formatter(_tick_formatter())
    return fig, layout


def side_by_side(path, render_srgb, reference_srgb, error_rgb, vmax: float, titles) -> dict:
    """Write the titled three-panel figure ``path`` (PNG, atomically) and return its layout.

    Parameters
    ----------
    path : str or Path
    render_srgb, reference_srgb, error_rgb, vmax, titles
        As for :func:`side_by_side_figure`.

    Returns
    -------
    dict
        The layout (:func:`side_by_side_figure`); the PNG carries it as JSON in its
        ``renderlab:layout`` text chunk.
    """
    fig, layout = side_by_side_figure(render_srgb, reference_srgb, error_rgb, vmax, titles)
    meta = {"Title": "renderlab vs Mitsuba reference",
            "Description": " | ".join(layout["titles"]), LAYOUT_KEY: json.dumps(layout)}
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png", dpi=_DPI, facecolor="white", metadata=meta)
    return layout


def _tick_formatter():
    """Colour bar tick labels: ``0`` and three significant digits."""
    from matplotlib.ticker import FuncFormatter

    return FuncFormatter(lambda v, _pos: "0" if v == 0 else f"{v:.3g}")


def method_metrics(test, ref, result_id, ref_id, object_shading, object_names=None,
                   mask=None) -> dict:
    """Error over the pixels of each shading method's objects.

    Parameters
    ----------
    test, ref : (H, W, 3) float
        Linear RGB (renderlab, reference).
    result_id, ref_id : (H, W) int
        Visible object per pixel in each image, -1 for background (ids that name no
        object of ``object_shading`` count as background).
    object_shading : sequence of str
        Each object's shading method, in scene order (``Plan.object_shading``).
    object_names : sequence of str, optional
    mask : (H, W) bool, optional
        Further restrict the pixels (default all).

    Returns
    -------
    dict
        Per method, in order of first use: ``objects`` (names), ``pixels`` (where both
        images see an object of the method: the pixels scored), ``pixels_renderlab``,
        ``pixels_reference``, then ``rmse``, ``relmse``, ``psnr``, ``max_abs_error``, ``flip``
        (the mean of FLIP's per-pixel map over those pixels), ``p50/p95/p99_abs_error``;
        when no pixel is scored, those are nan and ``why`` says why.
    """
    from renderlab.metrics.image import flip, max_abs_error, psnr, relmse, rmse

    a, b = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    methods = list(dict.fromkeys(object_shading))
    names = list(object_names) if object_names is not None else [
        f"object{i}" for i in range(len(object_shading))]
    lut = np.array([methods.index(m) for m in object_shading] + [-1], np.int64)

    def method_of(ids):
        ids = np.asarray(ids, np.int64)
        ok = (ids >= 0) & (ids < len(object_shading))
        return lut[np.where(ok, ids, len(object_shading))]

    mr, mf = method_of(result_id), method_of(ref_id)
    keep = np.ones(mr.shape, bool) if mask is None else np.asarray(mask, bool)
    flip_map = None
    out = {}
    for k, m in enumerate(methods):
        sel = (mr == k) & (mf == k) & keep
        n, nr, nf = int(sel.sum()), int(((mr == k) & keep).sum()), int(((mf == k) & keep).sum())
        row = {"objects": [names[i] for i, s in enumerate(object_shading) if s == m],
               "pixels": n, "pixels_renderlab": nr, "pixels_reference": nf}
        if n == 0:
            row |= {key: float("nan") for key in _METHOD_KEYS}
            row["why"] = _why_empty(nr, nf)
        else:
            if flip_map is None:
                flip_map = flip(a, b, return_map=True)[1]
            row |= {"rmse": rmse(a, b, sel), "relmse": relmse(a, b, sel), "psnr": psnr(a, b, sel),
                    "max_abs_error": max_abs_error(a, b, sel),
                    "flip": float(np.mean(flip_map[sel], dtype=np.float64))}
            row |= abs_error_percentiles(a, b, sel)
        out[m] = row
    return out


def _why_empty(n_render: int, n_ref: int) -> str:
    """Why a method's row has no pixel, from each image's count of its pixels."""
    if n_render == 0 and n_ref == 0:
        return "no pixel: neither image shows its objects"
    if n_render == 0:
        return f"no pixel: renderlab shows none of its objects (reference: {n_ref} px)"
    if n_ref == 0:
        return f"no pixel: the reference shows none of its objects (renderlab: {n_render} px)"
    return (f"no pixel where both show its objects (renderlab {n_render} px, "
            f"reference {n_ref} px)")


def compare(result_image, result_object_id, result_depth, reference, out_dir,
            data_range: float = 1.0, *, label: str | None = None, object_shading=None,
            object_names=None) -> dict:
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
    label : str, optional
        The renderlab panel's title in ``side_by_side.png`` (default ``"renderlab"``), e.g.
        ``"renderlab (zbuffer + phong, 1 sample)"``.
    object_shading : sequence of str, optional
        Each scene object's shading method (``Plan.object_shading``); given, the result has
        ``by_method`` (see :func:`method_metrics`; the reference's object ids are the scene's
        object indices, as renderlab's are).
    object_names : sequence of str, optional
        The objects' names, for ``by_method``'s ``objects``.

    Returns
    -------
    dict
        What ``metrics.json`` holds: ``image`` (all pixels), ``image_no_terminator``
        (excluding shadow-terminator pixels, see ``metrics.visibility.terminator_mask``),
        ``visibility``, ``reference`` (hash, kind, variant, spp, ``noise_rmse``: the RMS of
        the reference's standard error, the floor below which an RMSE means nothing),
        ``heatmap_vmax`` (the error at the top of ``error.png``'s colormap), ``files``, and
        with ``object_shading`` ``by_method``. Non-finite numbers become null.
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
    if object_shading is not None:
        metrics["by_method"] = method_metrics(img, ref.rgb, result_object_id, ref.object_id,
                                              object_shading, object_names)
    _save_png(out / "error.png", heat)
    titles = (label or "renderlab",
              f"Mitsuba reference ({ref.meta.get('kind', '?')}, {ref.meta.get('spp', '?')} spp)",
              ERROR_TITLE)
    side_by_side(out / "side_by_side.png", linear_to_srgb(img), linear_to_srgb(ref.rgb), heat,
                 vmax, titles)
    metrics = _clean(metrics)
    with atomic_path(out / "metrics.json") as tmp:
        Path(tmp).write_text(json.dumps(metrics, indent=2, allow_nan=False))
    return metrics


def render_label(plan) -> str:
    """The renderlab panel's title in ``side_by_side.png``.

    Parameters
    ----------
    plan : renderlab.plan.Plan
        The render's plan.

    Returns
    -------
    str
        E.g. ``renderlab (zbuffer + flat/phong, 1 sample)``: the visibility method that ran,
        the shading methods, the samples per pixel.
    """
    n = plan.samples
    return (f"renderlab ({plan.visibility_run or plan.visibility} + "
            f"{'/'.join(plan.shading_methods)}, {n} sample{'' if n == 1 else 's'})")


def compare_result(result, reference, out_dir) -> dict:
    """:func:`compare` for a render's :class:`renderlab.pipeline.Result`: its image, object
    ids and depth, its method as the renderlab panel's title, and one ``by_method`` row per
    shading method its objects use.

    Parameters
    ----------
    result : renderlab.pipeline.Result
    reference : str, Path or renderlab.reference.cache.ReferenceImages
    out_dir : str or Path

    Returns
    -------
    dict
        See :func:`compare`.
    """
    plan = result.plan
    names = [o.name or f"object{i}" for i, o in enumerate(result.scene.objects)]
    return compare(result.image, result.object_id, result.depth, reference, out_dir,
                   label=render_label(plan), object_shading=plan.object_shading,
                   object_names=names)
