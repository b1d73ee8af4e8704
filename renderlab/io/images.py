"""Image files: sRGB PNG and linear EXR (R, G, B and a Z depth channel)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenEXR
from PIL import Image as PILImage

from renderlab.color.srgb import linear_to_srgb, to_uint8
from renderlab.io.atomic import atomic_path

__all__ = ["write_png", "write_exr", "read_exr"]


def write_png(path, rgb: np.ndarray) -> None:
    """Write (H, W, 3) linear RGB as an 8-bit sRGB PNG."""
    data = to_uint8(linear_to_srgb(rgb))
    with atomic_path(path) as tmp:
        PILImage.fromarray(data, mode="RGB").save(tmp, format="PNG")


def write_exr(path, rgb: np.ndarray, depth: np.ndarray | None = None,
              extra: dict | None = None) -> None:
    """Write linear float32 R, G, B (and Z where ``depth`` is given) planes to an EXR.

    Parameters
    ----------
    rgb : (H, W, 3) float
    depth : (H, W) float, optional
        View-space depth; background (+inf) is stored as +inf, as OpenEXR allows.
    extra : dict of str to (H, W) float, optional
        More named float32 planes.
    """
    rgb = np.asarray(rgb, np.float32)
    channels = {c: np.ascontiguousarray(rgb[..., k]) for k, c in enumerate("RGB")}
    if depth is not None:
        channels["Z"] = np.ascontiguousarray(depth, np.float32)
    for name, plane in (extra or {}).items():
        channels[name] = np.ascontiguousarray(plane, np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        OpenEXR.File(header, channels).write(str(tmp))


def read_exr(path) -> dict:
    """Read every channel of an EXR into a dict of float32 arrays (RGB as (H, W, 3))."""
    with OpenEXR.File(str(Path(path))) as f:
        return {name: np.asarray(ch.pixels, np.float32) for name, ch in f.channels().items()}
