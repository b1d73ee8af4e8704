"""CMY and CMYK (colour-science) of display-encoded sRGB values: what a printer receives.

The course's subtractive models (section 5.3): ink subtracts brightness from white paper.
Every conversion is colour-science's own (``colour.RGB_to_CMY``, ``CMY_to_CMYK``,
``CMYK_to_CMY``, ``CMY_to_RGB``) on values in [0, 1]: CMY = 1 - RGB; K = min(C, M, Y) and
C' = (C - K) / (1 - K) (and so for M, Y), with C' = M' = Y' = 0 where K = 1 (black).

An image's inks come from its sRGB-encoded values (``srgb.linear_to_srgb``: clamped to
[0, 1], then the sRGB curve, ``colour.cctf_encoding``'s to the bit), the same values its
PNG quantizes, never from the linear ones. Ink 0 is none, 1 is full coverage; 8-bit files
store round(ink * 255).

colour-science is imported by the conversions themselves, on their first call: its package
import (SciPy, matplotlib) is most of a command's start-up, and only CMYK output and
``renderlab color`` convert.
"""

from __future__ import annotations

import numpy as np

from renderlab.color.srgb import linear_to_srgb, to_uint8

__all__ = ["rgb_to_cmy", "cmy_to_rgb", "cmy_to_cmyk", "cmyk_to_cmy", "rgb_to_cmyk",
           "cmyk_to_rgb", "image_inks", "inks_uint8", "INKS", "CONVERSION"]

#: The inks in file order (Pillow's and TIFF's CMYK channel order).
INKS = ("c", "m", "y", "k")

#: What run.json records about a CMYK render.
CONVERSION = {
    "model": "cmyk",
    "encoding": "sRGB (colour.cctf_encoding), linear values clamped to [0, 1] first",
    "conversion": "colour.RGB_to_CMY -> colour.CMY_to_CMYK (on the sRGB-encoded values)",
    "quantization": "8-bit, round(ink * 255); 0 = no ink, 255 = full ink",
    "tiff": "image.tif: 8-bit CMYK, photometric separated, InkSet CMYK, deflate",
    "separations": "ink_c.png, ink_m.png, ink_y.png, ink_k.png: 8-bit gray, "
                   "255 - ink (ink as darkness on white paper)",
}


def _colour():
    import colour

    return colour


def _f64(values) -> np.ndarray:
    return np.asarray(values, np.float64)


def rgb_to_cmy(rgb) -> np.ndarray:
    """(..., 3) sRGB-encoded RGB in [0, 1] to CMY in [0, 1] (``colour.RGB_to_CMY``)."""
    return np.asarray(_colour().RGB_to_CMY(_f64(rgb)), np.float64)


def cmy_to_rgb(cmy) -> np.ndarray:
    """(..., 3) CMY to sRGB-encoded RGB (``colour.CMY_to_RGB``)."""
    return np.asarray(_colour().CMY_to_RGB(_f64(cmy)), np.float64)


def cmy_to_cmyk(cmy) -> np.ndarray:
    """(..., 3) CMY to (..., 4) CMYK (``colour.CMY_to_CMYK``; K = 1 gives C = M = Y = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):  # K = 1: 0/0, which colour zeroes
        return np.asarray(_colour().CMY_to_CMYK(_f64(cmy)), np.float64)


def cmyk_to_cmy(cmyk) -> np.ndarray:
    """(..., 4) CMYK to (..., 3) CMY (``colour.CMYK_to_CMY``: C = C'(1 - K) + K)."""
    return np.asarray(_colour().CMYK_to_CMY(_f64(cmyk)), np.float64)


def rgb_to_cmyk(rgb) -> np.ndarray:
    """(..., 3) sRGB-encoded RGB in [0, 1] to (..., 4) CMYK in [0, 1]."""
    return cmy_to_cmyk(rgb_to_cmy(rgb))


def cmyk_to_rgb(cmyk) -> np.ndarray:
    """(..., 4) CMYK in [0, 1] to (..., 3) sRGB-encoded RGB in [0, 1]."""
    return cmy_to_rgb(cmyk_to_cmy(cmyk))


def image_inks(linear: np.ndarray) -> np.ndarray:
    """(H, W, 3) linear RGB to (H, W, 4) float64 CMYK inks in [0, 1].

    The linear values are clamped to [0, 1] and sRGB-encoded exactly as for the PNG
    (``linear_to_srgb``); the CMY / CMYK conversion of those values runs in float64.
    """
    return rgb_to_cmyk(linear_to_srgb(linear))


def inks_uint8(inks: np.ndarray) -> np.ndarray:
    """(..., 4) inks in [0, 1] to uint8, round(ink * 255) (0 = no ink)."""
    return to_uint8(inks)
