"""The fused resolve pass equals the per-pixel definitions written as plain numpy, its
guard counts equal the separate guard's over its own outputs, and writing the image over
the shading buffer changes nothing but where it is stored."""

import numpy as np
import pytest

from renderlab import _threads
from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.resolve import nonfinite_counts, resolve, resolve_frame


def _case(rng, h, w, s, nf=7):
    prim = rng.integers(-1, nf, (h, w, s)).astype(np.int32)
    depth = np.where(prim >= 0, rng.random((h, w, s)) * 5, np.inf).astype(np.float32)
    fb = FragmentBuffer(prim=prim, depth=depth, bary=np.zeros((h, w, s, 2), np.float32),
                        offsets=np.full((s, 2), 0.5))
    rgb = rng.random((h, w, 3)).astype(np.float32)
    return fb, rgb, rng.integers(0, 3, nf).astype(np.int32)


def _numpy_resolve(fb, rgb, face_object, bg, alpha=None):
    seen = fb.prim >= 0
    a = seen.mean(axis=2) if alpha is None else np.asarray(alpha, np.float32).astype(np.float64)
    image = (rgb + (1.0 - a)[..., None] * np.asarray(bg, np.float32)).astype(np.float32)
    depth = np.where(seen, fb.depth, np.inf).min(axis=2).astype(np.float32)
    first = fb.prim[:, :, 0]
    obj = np.where(first >= 0, face_object[np.maximum(first, 0)], -1).astype(np.int32)
    return image, a.astype(np.float32), depth, obj


@pytest.mark.parametrize("parallel", [False, True], ids=["one thread", "all threads"])
@pytest.mark.parametrize("s", [1, 4])
def test_resolve_equals_the_numpy_definitions(parallel, s, monkeypatch):
    monkeypatch.setattr(_threads, "PARALLEL_MIN", 0 if parallel else 10**12)
    rng = np.random.default_rng(3)
    bg = (0.2, 0.4, 0.6)
    for given in (False, True):
        fb, rgb, fo = _case(rng, 13, 17, s)
        alpha = rng.random((13, 17)).astype(np.float32) if given else None
        want = _numpy_resolve(fb, rgb, fo, bg, alpha)
        for got in (resolve(fb, rgb, fo, bg, alpha), resolve_frame(fb, rgb, fo, bg, alpha)[:4]):
            for g, w in zip(got, want):
                assert g.dtype == w.dtype
                np.testing.assert_array_equal(g, w)


def test_guard_counts_equal_the_separate_guard():
    rng = np.random.default_rng(4)
    seen = set()
    for _ in range(60):
        fb, rgb, fo = _case(rng, 9, 11, int(rng.integers(1, 4)))
        k = int(rng.integers(0, 4))
        rgb[rng.integers(0, 9, k), rng.integers(0, 11, k), rng.integers(0, 3, k)] = \
            rng.choice(np.array([np.nan, np.inf, -np.inf], np.float32), k)
        k = int(rng.integers(0, 3))
        fb.depth[rng.integers(0, 9, k), rng.integers(0, 11, k), 0] = np.nan
        frame = resolve_frame(fb, rgb, fo, (0.1, 0.1, 0.1))
        want = nonfinite_counts(frame.image, frame.alpha, frame.depth, frame.object_id)
        assert (frame.bad, frame.bad_depth) == want
        seen.add(want != (0, 0))
    assert seen == {True, False}


def test_image_over_the_shading_buffer_only_when_handed_over():
    rng = np.random.default_rng(5)
    fb, rgb, fo = _case(rng, 8, 10, 2)
    kept = rgb.copy()
    fresh = resolve_frame(fb, rgb, fo, (0.3, 0.2, 0.1))
    np.testing.assert_array_equal(rgb, kept)             # not handed over: left alone
    over = resolve_frame(fb, rgb, fo, (0.3, 0.2, 0.1), out=True)
    assert over.image is rgb
    np.testing.assert_array_equal(over.image, fresh.image)
    big = np.concatenate([kept, kept], axis=1)            # a view of another array
    view = big[:, :10]
    before = big.copy()
    frame = resolve_frame(fb, view, fo, (0.3, 0.2, 0.1), out=True)
    assert not np.shares_memory(frame.image, big)
    np.testing.assert_array_equal(big, before)
