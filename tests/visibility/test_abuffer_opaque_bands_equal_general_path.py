"""A band of opaque triangles only (:func:`~renderlab.visibility.abuffer.kernel._arrive_opaque`,
``_emit_opaque``, ``_emit_opaque1``) keeps the nearest opaque fragment of each sample
instead of lists. Against two independent truths on raw screen triangles: the general band
path (the same triangles plus a transparent sliver that covers no sample but puts a
transparent triangle into every band), which must give every list, id and band counter
bitwise the same, and the readable reference (:mod:`renderlab.visibility.abuffer.reference`).
NaN depths make an opaque band fall back to the general path."""

import numba
import numpy as np
import pytest

from renderlab.raster.core import triangle_table
from renderlab.raster.samples import sample_offsets
from renderlab.visibility.abuffer import kernel as K
from renderlab.visibility.abuffer import reference


def _setup(xy, z, w, h, offsets):
    """The raster core's table, as :func:`renderlab.raster.core.table_of` builds it, and
    the sample boxes."""
    m = len(xy)
    E, TL = np.empty((m, 3, 4)), np.empty((m, 3), np.bool_)
    inva, valid = np.empty(m), np.empty(m, np.bool_)
    triangle_table(xy, E, TL, inva, valid)
    bbox = np.empty((m, 4), np.int32)
    K.sample_boxes(xy, valid, offsets, w, h, bbox)
    return (E, TL, inva, np.array(z, np.float64)), valid, bbox


def _lists(tab, bbox, offsets, w, h, opaque):
    face = np.arange(len(bbox), dtype=np.int32) * 3
    return K.fragment_lists(tab, bbox, offsets, w, h, opaque, face)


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


def _poisoned(tab, poison):
    """``poison``: (triangle, "inva" or "z0", value) put into the table."""
    E, TL, inva, z = (a.copy() for a in tab)
    for t, what, v in poison:
        if what == "inva":
            inva[t] = v
        else:
            z[t, 0] = v
    return E, TL, inva, z


def _check(xy, z, w, h, offsets, poison=()):
    m = len(xy)
    # the sliver: 0.1 px wide between sample columns, top to bottom, submitted last
    gap = np.sort(np.unique(offsets[:, 0]))
    x = 3.0 + (gap[0] + 0.02 if len(gap) == 1 else 0.5 * (gap[0] + gap[1]) - 0.05)
    sliver = np.array([[[x, -2.0], [x + 0.1, -2.0], [x + 0.05, h + 2.0]]])
    tab, valid, bbox = _setup(xy, z, w, h, offsets)
    tab2, _, bbox2 = _setup(np.concatenate([xy, sliver]),
                            np.concatenate([z, np.full((1, 3), 0.5)]), w, h, offsets)
    tab, tab2 = _poisoned(tab, poison), _poisoned(tab2, poison)
    fast = _lists(tab, bbox, offsets, w, h, np.ones(m, bool))
    general = _lists(tab2, bbox2, offsets, w, h, np.r_[np.ones(m, bool), False])
    names = ("pixel_start", "frag_tri", "frag_face", "frag_z", "frag_mask", "band stats",
             "ids")
    for name, a, b in zip(names, fast[:7], general[:7]):
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert fast[7] == general[7]
    # the reference: every fragment built, the hidden ones removed, depth order
    start, f_tri, f_z, f_mask, ids, counters = reference.abuffer_lists(
        xy, tab, valid, np.ones(m, bool), offsets, w, h)
    for name, a, b in zip(names, fast[:5], (start, f_tri, f_tri * 3, f_z, f_mask)):
        np.testing.assert_array_equal(a, b, err_msg=name)
    np.testing.assert_array_equal(fast[6], ids)
    bs = fast[5]
    built, kept, covered = counters[0], counters[1], counters[5]
    assert bs[:, 4].sum() == built and bs[:, 0].sum() == covered and bs[:, 7].sum() == kept
    assert bs[:, 1].sum() + bs[:, 2].sum() == built - kept
    return fast


@pytest.mark.parametrize("samples", [1, 4, 16])
@pytest.mark.parametrize("ties", [False, True])
@pytest.mark.parametrize("seed", range(3))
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
                  poison=[(big[0], "inva", np.nan), (big[1], "z0", np.nan)])
    # NaN fragments are kept (never hidden, never the nearest): the opaque band alone
    # would have dropped them
    kept = set(fast[1].tolist())
    assert big[0] in kept and big[1] in kept


def test_infinite_depth_kept_but_not_visible():
    w, h = 21, 17
    xy = np.array([[[1.0, 1.0], [20.0, 1.5], [2.0, 16.0]]])
    z = np.full((1, 3), 0.5)
    fast = _check(xy, z, w, h, sample_offsets(1), poison=[(0, "inva", np.inf)])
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
    # every band built straight into place (as the bands that did not fit the buffer are)
    w, h = 37, 29
    offsets = sample_offsets(samples)
    xy, z = _scene(11, 60, w, h, True)
    tab, valid, bbox = _setup(xy, z, w, h, offsets)
    nb = max(1, -(-h // K.BAND_H))
    band_ptr, items = K.bin_bands(bbox, K.BAND_H, nb)
    opaque = np.ones(len(xy), bool)
    start, f_tri, f_z, f_mask, want, _ = reference.abuffer_lists(xy, tab, valid, opaque,
                                                                 offsets, w, h)
    n = int(start[-1])
    out = np.empty(n, np.int32), np.full(n, np.nan), np.zeros(n, np.uint64)
    ids = np.empty((h, w, samples), np.int32)
    K.build_lists(tab, bbox, band_ptr, items, offsets, w, h, K.BAND_H,
                  numba.get_num_threads(), opaque, True, np.arange(nb, dtype=np.int64),
                  start.copy(), start[:-1].copy(), *out, np.full(nb, -1, np.int64),
                  np.zeros((nb, 10), np.int64), ids, np.zeros((0, 3, 2)), False)
    for a, b in zip(out, (f_tri, f_z, f_mask)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ids, want)
