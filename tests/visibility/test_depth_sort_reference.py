"""The readable depth sort (``implementation: reference``) paints in the kernel's order:
the same visible piece at every sample (face, depth and barycentrics bit for bit), on the
chapter's example of surfaces viewed along the z axis, on cyclic overlap and
interpenetration with splitting, with splitting off (the naive painter's wrong image, the
same wrong image), and on coplanar overlaps (tie groups)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.visibility.depth_sort import depth_sort
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import (cyclic_bars, examples_in_suite, interpenetrating_pair, look_at, mesh,
                           pixel_ortho, random_triangles, raster_square, stack)

W, H = 24, 18


def _same(g, cam, samples=1, split=True):
    k = depth_sort(g, cam, None, samples, split)
    r = depth_sort(g, cam, None, samples, split, implementation="reference")
    bad = k.prim != r.prim
    assert not bad.any(), f"{bad.sum()} samples differ, e.g. {np.argwhere(bad)[:4].tolist()}"
    np.testing.assert_array_equal(k.depth, r.depth)
    np.testing.assert_array_equal(k.bary, r.bary)
    assert r.stats["pieces"] == k.stats["pieces"]
    return k, r


def test_surfaces_viewed_along_z_painted_farthest_first():
    """The chapter's example: viewing along the z axis, the surface of greatest depth is
    compared with the others; with no depth overlap it is painted first, and so on: three
    overlapping squares at three depths, listed nearest first, come out as the depth
    buffer has them, with no reordering."""
    w = h = 16
    g = mesh(*stack(raster_square(1.0, 1.0, 9.0, 9.0, -1.0, w, h),
                    raster_square(4.0, 4.0, 12.0, 12.0, -2.0, w, h),
                    raster_square(7.0, 7.0, 15.0, 15.0, -3.0, w, h)))
    cam = pixel_ortho(w, h)
    k, r = _same(g, cam)
    assert k.stats["reorders"] == 0 and k.stats["splits"] == 0
    assert np.array_equal(r.prim, zbuffer(g, cam, None, 1).prim)
    assert len(np.unique(r.prim[r.prim >= 0] // 2)) == 3          # all three show


@pytest.mark.parametrize("samples", [1, 4])
def test_cyclic_overlap_split(samples):
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    k, _ = _same(cyclic_bars(), cam, samples)
    assert k.stats["splits"] > 0


@pytest.mark.parametrize("samples", [1, 4])
def test_interpenetrating_pair_split(samples):
    g = mesh(*stack(*[(t, np.array([[0, 1, 2]])) for t in interpenetrating_pair()]))
    cam = look_at((0.3, 0.2, 5.0), (0, 0, 0), fov=50, width=W, height=H)
    k, _ = _same(g, cam, samples)
    assert k.stats["splits"] > 0


def test_without_splitting_the_same_wrong_image():
    """``split: false``: the cycle is painted as it stands, wrong against the depth
    buffer, and wrong in the same samples in both."""
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    k, r = _same(cyclic_bars(), cam, split=False)
    assert k.stats["unresolved"] > 0
    assert (r.prim != zbuffer(cyclic_bars(), cam, None, 1).prim).any()


@pytest.mark.parametrize("samples", [1, 4])
def test_coplanar_overlap_is_a_tie_group(samples):
    w = h = 16
    g = mesh(*stack(raster_square(1.0, 1.0, 11.0, 11.0, -1.0, w, h),
                    raster_square(5.0, 5.0, 15.0, 15.0, -1.0, w, h),
                    raster_square(3.0, 0.0, 8.0, 16.0, -1.0, w, h)))
    k, r = _same(g, pixel_ortho(w, h), samples)
    assert k.stats["tie_groups"] == r.stats["tie_groups"] == 1


@settings(max_examples=examples_in_suite(15), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 12), split=st.booleans(),
       samples=st.sampled_from([1, 4]))
def test_random_triangles(seed, n, split, samples):
    cam = look_at((0.2, 0.1, 4.0), (0, 0, -1), fov=60, width=W, height=H, near=0.5)
    _same(random_triangles(seed, n), cam, samples, split)
