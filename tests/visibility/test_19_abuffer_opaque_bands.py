"""The A-buffer's band of opaque triangles only (``_arrive_opaque``, ``_emit_opaque``,
``_emit_opaque1``) keeps the nearest opaque fragment of each sample instead of scratch
lists. Against two independent truths on raw screen triangles: the general band path (the
same triangles plus a transparent sliver that covers no sample but puts a transparent
triangle into every band), which must give every list, id and band counter bitwise the
same, and building every fragment first, then sorting and pruning (``_build_then_prune``,
``nearest_ids``). NaN depths make an opaque band fall back to the general path."""

import numba
import numpy as np
import pytest

from renderlab.raster.samples import sample_offsets
from renderlab.visibility import abuffer as A


def _setup(xy, z, w, h, offsets):
    m = len(xy)
    coef = np.empty((m, 16))
    flags = np.empty(m, np.int8)
    bbox = np.empty((m, 4), np.int32)
    A.triangle_coefficients(xy, z, w, h, offsets, coef, flags, bbox)
    return coef, flags, bbox


def _pruned(coef, flags, bbox, offsets, w, h, opaque):
    nb = max(1, -(-h // A._BAND_H))
    band_ptr, items = A._bin_bands(bbox, flags, A._BAND_H, nb)
    face = np.arange(len(coef), dtype=np.int32) * 3
    return A._build_pruned(coef, flags, bbox, band_ptr, items, offsets, w, h,
                           numba.get_num_threads(), opaque, face)


def _scene(seed, n, w, h, ties):
    rng = np.random.default_rng(seed)
    c = rng.uniform([0, 0], [w, h], (n, 1, 2))
    size = rng.choice([1.5, 4.0, 0.6 * w], n)[:, None, None]
    xy = c + rng.uniform(-1, 1, (n, 3, 2)) * size
    z = rng.uniform(0.1, 0.9, (n, 3))
    if ties:
        # coplanar duplicates (equal depth everywhere: ties go to the smaller index) and
        # constant depths shared by several triangles
        k = n // 3
        xy[k:2 * k] = xy[:k]
        z[k:2 * k] = z[:k]
        z[2 * k:] = np.round(z[2 * k:, :1], 1)
    return np.ascontiguousarray(xy), np.ascontiguousarray(z)


def _check(xy, z, w, h, offsets, poison=()):
    m = len(xy)
    # the sliver: 0.1 px wide between sample columns, top to bottom, submitted last
    gap = np.sort(np.unique(offsets[:, 0]))
    x = 3.0 + (gap[0] + 0.02 if len(gap) == 1 else 0.5 * (gap[0] + gap[1]) - 0.05)
    sliver = np.array([[[x, -2.0], [x + 0.1, -2.0], [x + 0.05, h + 2.0]]])
    xy2 = np.concatenate([xy, sliver])
    z2 = np.concatenate([z, np.full((1, 3), 0.5)])
    coef, flags, bbox = _setup(xy, z, w, h, offsets)
    coef2, flags2, bbox2 = _setup(xy2, z2, w, h, offsets)
    for t, col, v in poison:
        coef[t, col] = coef2[t, col] = v
    fast = _pruned(coef, flags, bbox, offsets, w, h, np.ones(m, bool))
    general = _pruned(coef2, flags2, bbox2, offsets, w, h, np.r_[np.ones(m, bool), False])
    names = ("pixel_start", "frag_tri", "frag_face", "frag_z", "frag_mask", "band stats",
             "ids")
    for name, a, b in zip(names, fast[:7], general[:7]):
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert fast[7] == general[7]
    # every fragment built, sorted, pruned: the same lists; the same nearest ids
    nb = max(1, -(-h // A._BAND_H))
    band_ptr, items = A._bin_bands(bbox, flags, A._BAND_H, nb)
    start, f_tri, f_z, f_mask, built, covered = A._build_then_prune(
        coef, flags, bbox, band_ptr, items, offsets, w, h, numba.get_num_threads(),
        np.ones(m, bool))
    for name, a, b in zip(names, fast[:5], (start, f_tri, f_tri * 3, f_z, f_mask)):
        np.testing.assert_array_equal(a, b, err_msg=name)
    ids = np.empty((h, w, len(offsets)), np.int32)
    A.nearest_ids(start, f_tri, f_mask, coef, offsets, w, h, ids)
    np.testing.assert_array_equal(fast[6], ids)
    bs = fast[5]
    assert bs[:, 4].sum() == built.sum() and bs[:, 0].sum() == covered.sum()
    assert bs[:, 1].sum() + bs[:, 2].sum() == built.sum() - len(f_tri)
    return fast


@pytest.mark.parametrize("samples", [1, 4, 16])
@pytest.mark.parametrize("ties", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_opaque_bands_equal_general_path(seed, ties, samples):
    w, h = 37, 29
    xy, z = _scene(seed, 60, w, h, ties)
    fast = _check(xy, z, w, h, sample_offsets(samples))
    assert fast[5][:, 1].sum() > 0          # some fragments dropped on arrival
    assert fast[1].size > 0


def test_one_sample_off_centre():
    # one sample not at the pixel centre: the general opaque emit (centre depth computed)
    w, h = 31, 23
    xy, z = _scene(7, 50, w, h, True)
    _check(xy, z, w, h, np.array([[0.3, 0.65]]))


@pytest.mark.parametrize("samples", [1, 4])
def test_nan_depth_falls_back_to_general_path(samples):
    w, h = 33, 27
    xy, z = _scene(3, 50, w, h, False)
    big = [t for t in range(50) if np.ptp(xy[t, :, 0]) > 8][:3]
    # NaN at every sample of one triangle, and a NaN corner depth of another (NaN at some
    # samples; centre depth NaN too)
    fast = _check(xy, z, w, h, sample_offsets(samples),
                  poison=[(big[0], 15, np.nan), (big[1], 12, np.nan)])
    # NaN fragments are kept (never hidden, never the nearest): the fast path alone would
    # have dropped them
    kept = set(fast[1].tolist())
    assert big[0] in kept and big[1] in kept


def test_infinite_depth_kept_but_not_visible():
    w, h = 21, 17
    xy = np.array([[[1.0, 1.0], [20.0, 1.5], [2.0, 16.0]]])
    z = np.full((1, 3), 0.5)
    fast = _check(xy, z, w, h, sample_offsets(1), poison=[(0, 15, np.inf)])
    assert fast[1].size > 0 and (fast[6] == -1).all()


def test_buffer_overflow_bands_rebuilt_in_place():
    # many tiny triangles at 64 samples: more kept fragments than the one-pass buffer holds
    w, h = 16, 16
    rng = np.random.default_rng(5)
    n = 6000
    c = rng.uniform([0, 0], [w, h], (n, 1, 2))
    xy = np.ascontiguousarray(c + rng.uniform(-0.7, 0.7, (n, 3, 2)))
    z = rng.uniform(0.1, 0.9, (n, 3))
    fast = _check(xy, z, w, h, sample_offsets(64))
    assert fast[7] < fast[1].size            # some bands did not fit the buffer


@pytest.mark.parametrize("samples", [1, 4])
def test_lists_written_in_place(samples):
    # mode 1 (the bands that did not fit the buffer), every band: at the reference's slots
    w, h = 37, 29
    offsets = sample_offsets(samples)
    xy, z = _scene(11, 60, w, h, True)
    coef, flags, bbox = _setup(xy, z, w, h, offsets)
    nb = max(1, -(-h // A._BAND_H))
    band_ptr, items = A._bin_bands(bbox, flags, A._BAND_H, nb)
    nth = numba.get_num_threads()
    opaque = np.ones(len(xy), bool)
    start, f_tri, f_z, f_mask, _, _ = A._build_then_prune(
        coef, flags, bbox, band_ptr, items, offsets, w, h, nth, opaque)
    n = int(start[-1])
    out = np.empty(n, np.int32), np.full(n, np.nan), np.zeros(n, np.uint64)
    ids = np.empty((h, w, samples), np.int32)
    A.build_pruned_lists(coef, flags, bbox, band_ptr, items, offsets, w, h, A._BAND_H, nth,
                         opaque, 1, np.arange(nb, dtype=np.int64), start.copy(),
                         start[:-1].copy(), *out, np.full(nb, -1, np.int64),
                         np.zeros((nb, 10), np.int64), ids)
    for a, b in zip(out, (f_tri, f_z, f_mask)):
        np.testing.assert_array_equal(a, b)
    want = np.empty_like(ids)
    A.nearest_ids(start, f_tri, f_mask, coef, offsets, w, h, want)
    np.testing.assert_array_equal(ids, want)
