"""sRGB encoding of linear RGB (colour-science), for PNG output and LDR metrics."""

from __future__ import annotations

import colour
import numpy as np

__all__ = ["linear_to_srgb", "srgb_to_linear", "to_uint8"]


def linear_to_srgb(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) linear RGB to sRGB-encoded values in [0, 1] (clamped first: the only clamp)."""
    return np.asarray(colour.cctf_encoding(np.clip(rgb, 0.0, 1.0), function="sRGB"),
                      np.float32)


def srgb_to_linear(srgb: np.ndarray) -> np.ndarray:
    """(..., 3) sRGB-encoded values in [0, 1] to linear RGB."""
    return np.asarray(colour.cctf_decoding(np.asarray(srgb, np.float64), function="sRGB"),
                      np.float32)


def to_uint8(srgb: np.ndarray) -> np.ndarray:
    """(..., C) values in [0, 1] to uint8 with rounding."""
    return np.clip(np.rint(np.asarray(srgb) * 255.0), 0, 255).astype(np.uint8)
