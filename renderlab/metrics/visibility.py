"""Visibility metrics: is the same object visible through each pixel as in the reference?

Inputs are per-pixel object ids ``(H, W)`` int (-1 for background): renderlab's from its
FragmentBuffer, the reference's from the Mitsuba AOV pass (pixel-centre rays). A pixel
within ``radius`` pixels of a reference silhouette (an id change in the reference map) may
legitimately differ - rasterization and ray casting round an edge through a pixel centre
differently - so mismatches are counted both over all pixels and away from silhouettes.
A wrong object inside a surface, however small, counts as an interior mismatch.
"""

from __future__ import annotations

import numpy as np

__all__ = ["silhouette_mask", "visibility_metrics", "terminator_mask"]


def silhouette_mask(object_id, radius: int = 1) -> np.ndarray:
    """(H, W) bool: pixels with a different id within ``radius`` (Chebyshev distance), so
    both sides of every edge.

    Parameters
    ----------
    object_id : (H, W) int
    radius : int
    """
    ids = np.asarray(object_id)
    h, w = ids.shape
    pad = np.pad(ids, radius, mode="edge")
    out = np.zeros((h, w), bool)
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            if dy or dx:
                out |= pad[radius + dy:radius + dy + h, radius + dx:radius + dx + w] != ids
    return out


def visibility_metrics(result_id, ref_id, result_depth=None, ref_depth=None, mask=None,
                       radius: int = 1, return_masks: bool = False) -> dict:
    """Fraction of pixels whose visible object differs, and depth error where it agrees.

    Parameters
    ----------
    result_id, ref_id : (H, W) int
        Visible object per pixel, -1 for background.
    result_depth, ref_depth : (H, W) float, optional
        Distance along the camera's forward axis; relative error where ids agree (>= 0).
    mask : (H, W) bool, optional
        Pixels to count (default all).
    radius : int
        Silhouette neighbourhood in pixels.
    return_masks : bool
        Add ``"masks"``: ``mismatch``, ``silhouette`` (H, W) bool arrays.

    Returns
    -------
    dict
        ``mismatch_fraction``, ``mismatch_pixels``, ``mismatch_fraction_interior`` (excluding
        pixels within ``radius`` of a reference silhouette), ``silhouette_pixels``,
        ``pixels``; with depths
        ``depth_rel_error_mean`` / ``depth_rel_error_max`` (nan when nothing agrees).
    """
    a, b = np.asarray(result_id), np.asarray(ref_id)
    if a.shape != b.shape:
        raise ValueError(f"id map shapes differ: {a.shape} vs {b.shape}")
    m = np.ones(a.shape, bool) if mask is None else np.asarray(mask, bool)
    mismatch = (a != b) & m
    sil = silhouette_mask(b, radius) & m
    interior = m & ~sil
    n, ni = int(m.sum()), int(interior.sum())
    out = {"pixels": n, "mismatch_pixels": int(mismatch.sum()),
           "mismatch_fraction": float(mismatch.sum() / n) if n else float("nan"),
           "silhouette_pixels": int(sil.sum()),
           "mismatch_fraction_interior":
               float((mismatch & interior).sum() / ni) if ni else float("nan")}
    if result_depth is not None and ref_depth is not None:
        agree = m & (a == b) & (b >= 0)
        da, db = np.asarray(result_depth, np.float64), np.asarray(ref_depth, np.float64)
        ok = agree & np.isfinite(da) & np.isfinite(db) & (np.abs(db) > 0)
        rel = np.abs(da[ok] - db[ok]) / np.abs(db[ok])
        out["depth_rel_error_mean"] = float(rel.mean()) if rel.size else float("nan")
        out["depth_rel_error_max"] = float(rel.max()) if rel.size else float("nan")
        out["depth_pixels"] = int(ok.sum())
    if return_masks:
        out["masks"] = {"mismatch": mismatch, "silhouette": sil}
    return out


def terminator_mask(position, sh_normal, geo_normal, camera, lights, valid=None) -> np.ndarray:
    """(H, W) bool: pixels on a shadow terminator of some light.

    There the shading normal faces the light but the geometric normal does not (or the
    reverse), both first negated where the viewer sees the geometric surface's back.
    Mitsuba's own BSDFs return 0 there while the course's model lights the pixel, so
    metrics against the path-traced references (``kind: physical`` or ``direct``) mask
    them (``docs/design.md``, "The ground truth: Mitsuba 3").

    Parameters
    ----------
    position, sh_normal, geo_normal : (H, W, 3) float
        AOVs at the pixel centres.
    camera : renderlab.scene.camera.CameraModel
    lights : iterable of scene lights (``type`` point / directional / area; others ignored)
    valid : (H, W) bool, optional
        Pixels that see a surface (default: non-zero geometric normal).
    """
    pos = np.asarray(position, np.float64)
    gn, sn = np.asarray(geo_normal, np.float64), np.asarray(sh_normal, np.float64)
    view = (camera.eye - pos) if camera.perspective else np.broadcast_to(-camera.forward,
                                                                         pos.shape)
    side = np.where(np.sum(gn * view, -1, keepdims=True) < 0, -1.0, 1.0)  # per face
    gn, sn = gn * side, sn * side
    mask = np.zeros(pos.shape[:2], bool)
    for light in lights:
        if light.type == "point":
            ldir = np.asarray(light.position, np.float64) - pos
        elif light.type == "directional":
            ldir = np.broadcast_to(-np.asarray(light.direction, np.float64), pos.shape)
        elif light.type == "area":
            ldir = np.asarray(light.center, np.float64) - pos
        else:
            continue
        mask |= (np.sum(gn * ldir, -1) > 0) != (np.sum(sn * ldir, -1) > 0)
    if valid is None:
        valid = np.any(gn != 0, axis=-1)
    return mask & np.asarray(valid, bool)
