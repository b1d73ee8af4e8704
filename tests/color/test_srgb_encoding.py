"""The sRGB encoding of every PNG is colour-science's piecewise curve (IEC 61966-2-1), not a
2.2 gamma: known pairs, the dark tones where the two differ, the round trip, the bytes."""

import numpy as np
import pytest
from PIL import Image

from renderlab.color.srgb import linear_to_srgb, srgb_to_linear, to_uint8
from renderlab.io.images import write_png
from tests.helpers import tol


def _iec_61966(x):
    """The standard written out (float64): linear segment below 0.0031308, else a 2.4 power."""
    x = np.asarray(x, np.float64)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


#: 4-decimal values of the encoded pairs (the standard's table values).
@pytest.mark.parametrize("linear,encoded", [
    (0.0, 0.0),
    (0.0031308, 0.04045),      # the knee: 12.92 * 0.0031308
    (0.001, 0.01292),          # dark tone on the linear segment (x ** (1/2.2) gives 0.0433)
    (0.01, 0.09985),           # dark tone on the power segment (x ** (1/2.2) gives 0.1233)
    (0.18, 0.46136),           # 18 % grey
    (0.5, 0.73536),
    (1.0, 1.0),
])
def test_known_pairs(linear, encoded):
    assert float(linear_to_srgb(np.float32(linear))) == pytest.approx(encoded, abs=5e-6)
    assert float(srgb_to_linear(encoded)) == pytest.approx(linear, abs=5e-6)


def test_png_bytes_of_known_tones(tmp_path):
    """The 8-bit values a PNG holds: a 2.2 gamma gives 8, 11, 19, 31, 117, 186 instead of the
    first six non-zero ones (dark tones off by up to 8/255)."""
    linear = np.array([0.0, 0.0005, 0.001, 0.0031308, 0.01, 0.18, 0.5, 1.0, 2.0, -0.5],
                      np.float32)
    expect = [0, 2, 3, 10, 25, 118, 188, 255, 255, 0]   # clamped to [0, 1] first
    img = np.repeat(linear[None, :, None], 3, axis=2)
    write_png(tmp_path / "t.png", img)
    got = np.asarray(Image.open(tmp_path / "t.png"))
    assert got.dtype == np.uint8 and got.shape == (1, len(linear), 3)
    assert got[0, :, 0].tolist() == expect
    assert (got == got[..., :1]).all()


def test_curve_is_the_standard_on_every_16_bit_input():
    x = np.arange(1 << 16, dtype=np.float64) / ((1 << 16) - 1)
    enc = linear_to_srgb(x)
    assert enc.dtype == np.float32
    assert np.abs(enc - _iec_61966(x)).max() <= tol.f32_ulp   # the float32 result's rounding
    # and not the 2.2 gamma it is easily mistaken for
    gamma = np.abs(to_uint8(enc).astype(int) - to_uint8(x ** (1 / 2.2)).astype(int))
    assert gamma.max() >= 8


def test_round_trip():
    rng = np.random.default_rng(7)
    x = np.concatenate([rng.random(10_000), [0.0, 0.0031308, 0.04045, 1.0]])
    assert np.abs(srgb_to_linear(linear_to_srgb(x)) - x).max() <= 4 * tol.f32_ulp
    s = rng.random(10_000)
    assert np.abs(linear_to_srgb(srgb_to_linear(s)) - s).max() <= 4 * tol.f32_ulp


def test_clamp_is_the_only_change_outside_the_range():
    enc = linear_to_srgb(np.array([[-1.0, 0.5, 7.0]], np.float32))
    assert enc[0, 0] == 0.0 and enc[0, 2] == 1.0
    assert to_uint8(enc).tolist() == [[0, 188, 255]]
