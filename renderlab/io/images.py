"""Image files: sRGB PNG, linear EXR (R, G, B and a Z depth channel), 8-bit CMYK TIFF.

Every writer takes a path (written atomically, :mod:`renderlab.io.atomic`) or an open
binary file object (a :class:`~renderlab.io.atomic.FileSet`'s temporary), so a full disk
or a refused folder is an ``OSError`` with its errno from every format, OpenEXR's too.

Large images: the PNG's 8-bit sRGB codes are ``srgb.linear_to_srgb`` (colour-science's
encoding, to the bit) then ``to_uint8``, computed exactly but without its float64
temporaries (:func:`srgb8`); the EXR is written from the (H, W, 3) image as it is (no
per-channel copies), ZIP-compressed by default (lossless; ``benchmarks/write_time.py``
measures the others).
"""

from __future__ import annotations

import contextlib
import functools
from pathlib import Path

import numpy as np
import OpenEXR
from numba import njit, prange
from PIL import Image as PILImage
from PIL import TiffImagePlugin

from renderlab.color.srgb import linear_to_srgb, to_uint8
from renderlab.io.atomic import atomic_file

__all__ = ["write_png", "write_gray_png", "write_tiff_cmyk", "write_exr", "read_exr",
           "srgb8", "EXR_COMPRESSIONS", "EXR_LOSSY", "EXR_DEFAULT_COMPRESSION"]

#: OpenEXR compressions by the name ``write_exr`` takes.
EXR_COMPRESSIONS = {
    "none": OpenEXR.NO_COMPRESSION, "rle": OpenEXR.RLE_COMPRESSION,
    "zips": OpenEXR.ZIPS_COMPRESSION, "zip": OpenEXR.ZIP_COMPRESSION,
    "piz": OpenEXR.PIZ_COMPRESSION, "pxr24": OpenEXR.PXR24_COMPRESSION,
    "b44": OpenEXR.B44_COMPRESSION, "b44a": OpenEXR.B44A_COMPRESSION,
    "dwaa": OpenEXR.DWAA_COMPRESSION, "dwab": OpenEXR.DWAB_COMPRESSION,
    "zstd": OpenEXR.ZSTD_COMPRESSION,
}
#: Lossy for float32 channels: only when asked for, never a default.
EXR_LOSSY = frozenset({"pxr24", "b44", "b44a", "dwaa", "dwab"})
#: Lossless and readable by every OpenEXR (ZSTD needs OpenEXR >= 3.5 to read); chosen from
#: ``python -m benchmarks.write_time`` (README, Large images).
EXR_DEFAULT_COMPRESSION = "zip"


@contextlib.contextmanager
def _target(dest):
    """A binary file object for ``dest``: itself if it is one, else an atomic file."""
    if hasattr(dest, "write"):
        yield dest
    else:
        with atomic_file(dest) as fh:
            yield fh


# --------------------------------------------------------------------------- sRGB, 8 bit
@functools.lru_cache(maxsize=1)
def _srgb8_thresholds() -> np.ndarray:
    """(255,) float32 ``t``: ``to_uint8(linear_to_srgb(x)) == #{k : t[k] <= x}``.

    ``t[k - 1]`` is the smallest float32 whose code is at least k, found by bisection over
    the float32 bit patterns of [0, 1] with ``linear_to_srgb``, so the codes are its own
    wherever that encoding is monotone in x: clamping, the sRGB curve (its tiny
    step at the 0.0031308 break falls inside code 10), rounding to float32 and to 8 bits
    all are (``tests/io/test_outputs_hostile.py`` compares them on many values).
    """
    k = np.arange(1, 256)
    lo = np.zeros(255, np.uint32)                                   # code(0.0) = 0 < k
    hi = np.full(255, np.float32(1.0).view(np.uint32), np.uint32)   # code(1.0) = 255 >= k
    while True:
        todo = hi - lo > 1
        if not todo.any():
            return hi.view(np.float32).copy()
        mid = lo + (hi - lo) // 2
        ge = to_uint8(linear_to_srgb(mid.view(np.float32))) >= k
        hi = np.where(todo & ge, mid, hi)
        lo = np.where(todo & ~ge, mid, lo)


@njit(cache=True, parallel=True)
def _encode8(flat, thresholds, out):
    n = thresholds.size
    for i in prange(flat.size):
        x = flat[i]
        lo, hi = 0, n
        while lo < hi:                 # how many thresholds are <= x (NaN: none)
            mid = (lo + hi) >> 1
            if thresholds[mid] <= x:
                lo = mid + 1
            else:
                hi = mid
        out[i] = lo


def srgb8(rgb: np.ndarray, band_pixels: int = 1 << 18) -> np.ndarray:
    """(..., 3) linear RGB to uint8 sRGB codes: ``to_uint8(linear_to_srgb(rgb))``, exactly.

    float32 input (the pipeline's) goes through the 255 code thresholds (a compiled search,
    1 byte out per value, no temporaries); other dtypes through ``linear_to_srgb`` in bands of
    whole rows of about ``band_pixels`` pixels (bounded float64 temporaries).
    """
    rgb = np.asarray(rgb)
    out = np.empty(rgb.shape, np.uint8)
    if rgb.dtype == np.float32:
        _encode8(np.ascontiguousarray(rgb).reshape(-1), _srgb8_thresholds(), out.reshape(-1))
        return out
    if rgb.ndim < 2:
        return to_uint8(linear_to_srgb(rgb))
    band = max(1, band_pixels // max(1, int(np.prod(rgb.shape[1:-1]))))
    for r in range(0, rgb.shape[0], band):
        out[r:r + band] = to_uint8(linear_to_srgb(rgb[r:r + band]))
    return out


# --------------------------------------------------------------------------- writers
def write_png(path, rgb: np.ndarray) -> None:
    """Write (H, W, 3) linear RGB as an 8-bit sRGB PNG (to a path or a binary file)."""
    data = srgb8(rgb)
    with _target(path) as fh:
        PILImage.fromarray(data, mode="RGB").save(fh, format="PNG")


def write_gray_png(path, data: np.ndarray) -> None:
    """Write (H, W) uint8 values as they are, as an 8-bit grayscale PNG."""
    data = np.ascontiguousarray(data, np.uint8)
    with _target(path) as fh:
        PILImage.fromarray(data, mode="L").save(fh, format="PNG")


def write_tiff_cmyk(path, inks: np.ndarray) -> None:
    """Write (H, W, 4) uint8 inks, C, M, Y, K (0 = no ink, 255 = full), as a CMYK TIFF.

    Pillow's ``CMYK`` mode stores the values as they are with photometric interpretation
    5 (separated); the InkSet tag says CMYK (1) so tifffile and printers need not assume
    it. Deflate-compressed (Pillow's libtiff; tifffile decodes it with zlib alone).
    """
    inks = np.ascontiguousarray(inks, np.uint8)
    info = TiffImagePlugin.ImageFileDirectory_v2()
    info[332] = 1           # InkSet: CMYK
    info.tagtype[332] = 3   # SHORT
    with _target(path) as fh:
        PILImage.fromarray(inks, mode="CMYK").save(fh, format="TIFF", tiffinfo=info,
                                                   compression="tiff_adobe_deflate")


def write_exr(path, rgb: np.ndarray, depth: np.ndarray | None = None,
              extra: dict | None = None, compression: str = EXR_DEFAULT_COMPRESSION,
              threads: int = -1) -> None:
    """Write linear float32 R, G, B (and Z where ``depth`` is given) planes to an EXR.

    Parameters
    ----------
    rgb : (H, W, 3) float
    depth : (H, W) float, optional
        View-space depth; background (+inf) is stored as +inf, as OpenEXR allows.
    extra : dict of str to (H, W) float, optional
        More named float32 planes.
    compression : str
        A key of :data:`EXR_COMPRESSIONS`; the lossy ones (:data:`EXR_LOSSY`) only when
        asked for.
    threads : int
        OpenEXR's ``num_threads`` for this file (-1: its global pool).

    Written to a path atomically, or into an open binary file (OpenEXR's stream writer,
    whose failed writes raise the stream's ``OSError``).
    """
    if compression not in EXR_COMPRESSIONS:
        raise ValueError(f"EXR compression {compression!r}: expected one of "
                         f"{', '.join(EXR_COMPRESSIONS)}")
    # One (H, W, 3) "RGB" array: OpenEXR writes it as R, G, B planes without copies.
    channels = {"RGB": np.ascontiguousarray(rgb, np.float32)}
    if depth is not None:
        channels["Z"] = np.ascontiguousarray(depth, np.float32)
    for name, plane in (extra or {}).items():
        channels[name] = np.ascontiguousarray(plane, np.float32)
    header = {"compression": EXR_COMPRESSIONS[compression], "type": OpenEXR.scanlineimage}
    with _target(path) as fh:
        OpenEXR.File(header, channels, num_threads=threads).write(fh)


def read_exr(path) -> dict:
    """Read every channel of an EXR into a dict of float32 arrays (RGB as (H, W, 3))."""
    with OpenEXR.File(str(Path(path))) as f:
        return {name: np.asarray(ch.pixels, np.float32) for name, ch in f.channels().items()}


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
