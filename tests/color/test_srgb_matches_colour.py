"""renderlab's sRGB curves are colour-science's to the bit (``colour.cctf_encoding`` and
``cctf_decoding``, ``function="sRGB"``), which stays their reference: renderlab writes them
out only to spare every render colour-science's package import."""

import colour
import numpy as np

from renderlab.color.srgb import linear_to_srgb, srgb_to_linear


def _values() -> np.ndarray:
    """float32: a 2^-18 grid of [0, 1], float32 neighbours of the knee, random values,
    values outside [0, 1], the ends and NaN."""
    grid = np.arange(0, 1 + 2.0 ** -18, 2.0 ** -18)
    knee = np.float32(0.0031308).view(np.int32) + np.arange(-64, 65, dtype=np.int32)
    rng = np.random.default_rng(7)
    return np.concatenate([
        grid.astype(np.float32), knee.view(np.float32), rng.random(100_000, np.float32),
        rng.normal(0.5, 2.0, 10_000).astype(np.float32),
        np.array([0.0, -0.0, 1.0, np.nextafter(1.0, 2.0), 1e-30, -1e-30, np.nan], np.float32)])


def test_encoding_is_colours_bit_for_bit():
    x = _values().reshape(-1, 1)
    want = np.asarray(colour.cctf_encoding(np.clip(x, 0.0, 1.0), function="sRGB"), np.float32)
    got = linear_to_srgb(x)
    assert got.dtype == np.float32
    assert np.array_equal(got.view(np.uint32), want.view(np.uint32))


def test_decoding_is_colours_bit_for_bit():
    v = _values()
    knee = np.float32(0.04045).view(np.int32) + np.arange(-64, 65, dtype=np.int32)
    v = np.concatenate([v, knee.view(np.float32)])
    v = np.where(np.isnan(v), 0.5, v).astype(np.float32)
    want = np.asarray(colour.cctf_decoding(np.asarray(v, np.float64), function="sRGB"),
                      np.float32)
    assert np.array_equal(srgb_to_linear(v).view(np.uint32), want.view(np.uint32))


def test_scalars_and_float64_input_match_too():
    for x in (0.18, np.float64(0.0031308), np.array([[0.2, 0.5, 0.9]])):
        want = np.asarray(colour.cctf_encoding(np.clip(x, 0.0, 1.0), function="sRGB"),
                          np.float32)
        assert np.array_equal(linear_to_srgb(x), want)
