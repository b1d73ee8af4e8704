"""sRGB encoding of linear RGB (IEC 61966-2-1), for PNG output and LDR metrics.

The two transfer functions are written out here, operation for operation as
colour-science's ``colour.cctf_encoding`` / ``cctf_decoding`` (``function="sRGB"``) compute
them in float64, because importing any part of colour-science runs its package import
(SciPy, matplotlib, some 1.3 s) and every render writes a PNG.
``tests/color/test_srgb_matches_colour.py`` holds them bit for bit to colour-science's.
"""

from __future__ import annotations

import numpy as np

__all__ = ["linear_to_srgb", "srgb_to_linear", "to_uint8"]

#: The linear value where the curve leaves its straight segment.
_KNEE = 0.0031308


def _encode(linear: np.ndarray) -> np.ndarray:
    """float64 sRGB encoding, as colour's ``eotf_inverse_sRGB`` computes it (its ``spow``
    is ``sign(x) * |x| ** p``: the same products in the same order give the same bits)."""
    return np.where(linear <= _KNEE, linear * 12.92,
                    1.055 * (np.sign(linear) * np.abs(linear) ** (1 / 2.4)) - 0.055)


def linear_to_srgb(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) linear RGB to sRGB-encoded values in [0, 1] (clamped first: the only clamp)."""
    return np.asarray(_encode(np.asarray(np.clip(rgb, 0.0, 1.0), np.float64)), np.float32)


def srgb_to_linear(srgb: np.ndarray) -> np.ndarray:
    """(..., 3) sRGB-encoded values in [0, 1] to linear RGB."""
    v = np.asarray(srgb, np.float64)
    knee = _encode(np.float64(_KNEE))
    s = (v + 0.055) / 1.055
    return np.asarray(np.where(knee >= v, v / 12.92, np.sign(s) * np.abs(s) ** 2.4),
                      np.float32)


def to_uint8(srgb: np.ndarray) -> np.ndarray:
    """(..., C) values in [0, 1] to uint8 with rounding."""
    return np.clip(np.rint(np.asarray(srgb) * 255.0), 0, 255).astype(np.uint8)
