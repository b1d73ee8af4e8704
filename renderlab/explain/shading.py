"""Shading figure: flat, Gouraud and Phong of the same scene side by side, each with its
error against the reference on one shared colour scale (a missed Gouraud highlight shows
at a glance)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image, srgb_image

__all__ = ["explain_part", "METHODS", "STAND_IN_SAMPLES", "with_shading", "reference_image",
           "describe"]

METHODS = ("flat", "gouraud", "phong")
#: The stand-in reference when no Mitsuba reference is available: Phong at this many
#: samples per pixel.
STAND_IN_SAMPLES = 16


def with_shading(scene, method: str, samples: int | None = None):
    """``scene`` with every object shaded by ``method`` (and ``samples`` per pixel)."""
    upd = {"shading": method}
    if samples is not None:
        upd["samples"] = samples
    objects = [o.model_copy(update={"shading": None}) for o in scene.objects]
    return scene.model_copy(update={"render": scene.render.model_copy(update=upd),
                                    "objects": objects})


def _render(scene, geometry):
    import renderlab

    if geometry is not None and getattr(geometry, "vertex_normals", True):
        return renderlab.render(scene, geometry, geometry_from="the explained render")
    return renderlab.render(scene)


def reference_image(ctx, geometry) -> tuple[np.ndarray, dict]:
    """The reference RGB (H, W, 3) and what it is (``kind``, ``label``, ``path``).

    The Mitsuba reference when a current one is cached (``ctx.reference`` None: under
    ``references/``; a folder: there, rendered with Mitsuba when missing or stale), else
    renderlab's Phong at :data:`STAND_IN_SAMPLES` samples per pixel, labelled as such.
    """
    scene = ctx.scene
    why = "no Mitsuba reference asked for (reference=False)"
    if ctx.reference is not False and scene.name:
        from renderlab.reference.cache import (
            _read_meta,
            load_reference,
            make_reference,
            reference_dir,
            reference_hash,
        )

        root = Path("references") if ctx.reference is None else Path(ctx.reference)
        digest = reference_hash(scene, geometry)
        names = (scene.name, f"{scene.name}-{digest[:10]}")
        for name in names:
            path = reference_dir(scene, root, name)
            meta = _read_meta(path)
            if meta is not None and meta.get("hash") == digest:
                return _mitsuba(load_reference(path), path, "cached")
        if ctx.reference is not None:
            res = make_reference(scene, geometry, root, name=names[1])
            return _mitsuba(load_reference(res.path), res.path, res.status)
        why = (f"no current Mitsuba reference for this scene at {scene.image.width}x"
               f"{scene.image.height} under {root}/ (renderlab reference makes one)")
    ref = _render(with_shading(scene, "phong", STAND_IN_SAMPLES), geometry)
    return ref.image, {"kind": "stand-in",
                       "label": f"stand-in: renderlab Phong, {STAND_IN_SAMPLES} samples/pixel",
                       "why": why, "path": None}


def _mitsuba(images, path, status):
    m = images.meta
    return images.rgb, {"kind": "mitsuba", "status": status, "path": str(path),
                        "label": f"Mitsuba reference ({m.get('kind')}, {m.get('spp')} spp)"}


def explain_part(ctx):
    """The shading figure and its numbers.

    Returns
    -------
    figures : dict
        ``shading``.
    numbers : dict
        ``reference`` (kind, label, path), ``error_scale`` (the shared maximum of the
        heatmaps: mean absolute linear-RGB error per pixel), and per method ``rmse``,
        ``mean_abs_error``, ``max_abs_error``.
    """
    r = ctx.result
    geo = r.geometry
    images = {m: _render(with_shading(ctx.scene, m), geo).image for m in METHODS}
    ref, about = reference_image(ctx, geo)
    ref = np.asarray(ref, np.float32)
    err = {m: np.abs(images[m].astype(np.float64) - ref).mean(axis=2) for m in METHODS}
    vmax = max(float(np.percentile(e, 99.9)) for e in err.values()) or 1e-6
    h, w = ref.shape[:2]
    fig, axes = new_figure(13, 2 * 13 / 4 * h / w + 1.0, ncols=4, nrows=2)
    for k, m in enumerate(METHODS):
        show_image(axes[k], srgb_image(images[m]), m)
        im = show_image(axes[4 + k], err[m], f"|{m} - reference|: mean {err[m].mean():.4f}",
                        cmap="inferno", vmin=0, vmax=vmax)
    show_image(axes[3], srgb_image(ref), about["label"])
    axes[7].axis("off")
    fig.colorbar(im, ax=axes[7], fraction=0.5, label="|error|, linear RGB (one scale)")
    numbers = {"reference": about, "error_scale": vmax, "error": "mean over RGB of "
               "|image - reference|, linear", "methods": {
                   m: {"rmse": float(np.sqrt(((images[m] - ref) ** 2).mean())),
                       "mean_abs_error": float(err[m].mean()),
                       "max_abs_error": float(err[m].max(initial=0))} for m in METHODS}}
    return {"shading": ("shading.png", png_bytes(fig))}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the shading figure."""
    return f"reference: {numbers['reference']['label']}" if name == "shading" else ""
