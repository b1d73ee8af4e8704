"""Image metrics on inputs with known answers."""

import numpy as np
import pytest

from renderlab.metrics.image import (RELMSE_EPS, flip, image_metrics, max_abs_error, psnr,
                                     relmse, rmse, ssim)


@pytest.fixture
def img():
    rng = np.random.default_rng(1)
    return rng.uniform(0.1, 0.8, (24, 32, 3))


def test_rmse_of_constant_offset(img):
    assert rmse(img + 0.05, img) == pytest.approx(0.05, rel=1e-12)
    assert rmse(img - 0.2, img) == pytest.approx(0.2, rel=1e-12)
    assert rmse(img, img) == 0.0


def test_rmse_with_mask(img):
    other = img.copy()
    other[:, :16] += 0.3
    mask = np.zeros(img.shape[:2], bool)
    mask[:, 16:] = True
    assert rmse(other, img, mask) == 0.0
    assert rmse(other, img, ~mask) == pytest.approx(0.3)
    assert rmse(other, img) == pytest.approx(np.sqrt(0.5 * 0.09))


def test_relmse_formula(img):
    ref = np.full((4, 4, 3), 0.5)
    test = ref + 0.1
    assert relmse(test, ref) == pytest.approx(0.01 / (0.25 + RELMSE_EPS))
    black = np.zeros((4, 4, 3))
    assert relmse(black + 0.1, black) == pytest.approx(0.01 / RELMSE_EPS)


def test_psnr_formula(img):
    assert psnr(img + 0.1, img) == pytest.approx(20.0, abs=1e-9)  # 10 log10(1 / 0.01)
    assert psnr(img + 0.01, img) == pytest.approx(40.0, abs=1e-9)
    assert psnr(img + 0.1, img, data_range=2.0) == pytest.approx(10 * np.log10(4 / 0.01))
    assert psnr(img, img) == float("inf")


def test_max_abs_error(img):
    other = img.copy()
    other[3, 4, 1] -= 0.37
    assert max_abs_error(other, img) == pytest.approx(0.37)


def test_ssim_identical_is_one_and_drops_with_noise(img):
    assert ssim(img, img) == pytest.approx(1.0, abs=1e-12)
    noisy = np.clip(img + np.random.default_rng(2).normal(0, 0.1, img.shape), 0, 1)
    assert ssim(noisy, img) < 0.9
    assert ssim(img[:5, :5], img[:5, :5]) == pytest.approx(1.0)  # tiny images still work


def test_flip_identical_is_zero(img):
    assert flip(img, img) == 0.0
    other = img.copy()
    other[8:16, 8:16] = 1.0
    mean, emap = flip(other, img, return_map=True)
    assert mean > 0 and emap.shape == img.shape[:2]
    assert emap[10, 10] > emap[0, 0]


def test_shape_mismatch_is_an_error(img):
    with pytest.raises(ValueError, match="shapes differ"):
        rmse(img[:, :-1], img)


def test_image_metrics_dict(img):
    m = image_metrics(img + 0.1, img)
    assert set(m) == {"rmse", "relmse", "psnr", "max_abs_error", "ssim", "flip", "pixels"}
    assert m["pixels"] == 24 * 32 and m["rmse"] == pytest.approx(0.1)
