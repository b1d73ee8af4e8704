"""The pipeline's output guard counts non-finite pixels in one compiled pass; the counts
equal plain numpy expressions of the same checks, for NaN, +-Inf in colour, alpha and
depth, and +inf depth on background (allowed) versus on a covered pixel (counted)."""

import numpy as np
import pytest

from renderlab import _threads
from renderlab.raster.resolve import nonfinite_counts


def _numpy_counts(image, alpha, depth, object_id):
    bad_rgb = ~np.isfinite(image).all(axis=-1)
    bad = int(bad_rgb.sum() + (~np.isfinite(alpha)).sum())
    bad_depth = int((np.isnan(depth) | ((object_id >= 0) & ~np.isfinite(depth))).sum())
    return bad, bad_depth


@pytest.mark.parametrize("parallel", [False, True], ids=["one thread", "all threads"])
def test_counts_equal_the_numpy_guard(parallel, monkeypatch):
    monkeypatch.setattr(_threads, "PARALLEL_MIN", 0 if parallel else 10**12)
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(100):
        h, w = (int(x) for x in rng.integers(1, 30, 2))
        image = rng.random((h, w, 3)).astype(np.float32)
        alpha = rng.random((h, w)).astype(np.float32)
        depth = rng.random((h, w)).astype(np.float32)
        obj = rng.integers(-1, 3, (h, w)).astype(np.int32)
        for arr in (image, alpha, depth):
            k = int(rng.integers(0, 4))
            idx = tuple(rng.integers(0, s, k) for s in arr.shape)
            arr[idx] = rng.choice(np.array([np.nan, np.inf, -np.inf], np.float32), k)
        want = _numpy_counts(image, alpha, depth, obj)
        assert nonfinite_counts(image, alpha, depth, obj) == want
        seen.add(want != (0, 0))
    assert seen == {True, False}


def test_background_depth_inf_is_allowed():
    image = np.zeros((2, 2, 3), np.float32)
    alpha = np.zeros((2, 2), np.float32)
    depth = np.full((2, 2), np.inf, np.float32)
    obj = np.full((2, 2), -1, np.int32)
    assert nonfinite_counts(image, alpha, depth, obj) == (0, 0)
    obj[0, 1] = 0
    assert nonfinite_counts(image, alpha, depth, obj) == (0, 1)
