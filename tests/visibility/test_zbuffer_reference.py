"""The depth buffer's readable reference (the chapter's algorithm in plain Python) gives
its kernel's FragmentBuffer bit for bit: the yardstick every other method is held to is
the algorithm as the course states it."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import (cyclic_bars, examples_in_suite, look_at, mesh, pixel_ortho, random_cubes,
                           random_triangles, raster_square, stack)

W, H = 24, 18


def _same(geometry, camera, mask=None, samples=1):
    kernel = zbuffer(geometry, camera, mask, samples)
    ref = zbuffer(geometry, camera, mask, samples, implementation="reference")
    np.testing.assert_array_equal(ref.prim, kernel.prim)
    np.testing.assert_array_equal(ref.depth, kernel.depth)
    np.testing.assert_array_equal(ref.bary, kernel.bary)
    for key in ("samples_covered", "samples_written", "samples_visible"):
        assert ref.stats[key] == kernel.stats[key], key
    assert ref.stats["implementation"] == "reference"
    return kernel


def test_squares_with_edges_on_sample_rows_and_columns():
    """Shared edges exactly on samples: the top-left rule gives each to one square."""
    w = h = 16
    g = mesh(*stack(raster_square(2.5, 2.5, 10.5, 10.5, -1.0, w, h),
                    raster_square(2.5, 10.5, 10.5, 14.5, -1.0, w, h),
                    raster_square(10.5, 2.5, 14.5, 10.5, -1.0, w, h),
                    raster_square(0.0, 0.0, 16.0, 16.0, -3.0, w, h)))
    for samples in (1, 4):
        fb = _same(g, pixel_ortho(w, h), None, samples)
        if samples == 1:
            # pixel centres y = 10.5 lie on a's bottom edge and b's top edge: b's (a top
            # edge), not a's; x = 10.5 on a's right edge and c's left edge: c's
            assert set(np.unique(fb.prim[10, 3:10, 0])) <= {2, 3}
            assert set(np.unique(fb.prim[3:10, 10, 0])) <= {4, 5}


def test_coplanar_overlap():
    """Two coplanar squares overlapping: depths equal up to rounding, and exactly where
    they tie the first drawn stays."""
    w = h = 16
    g = mesh(*stack(raster_square(1.0, 1.0, 11.0, 11.0, -1.0, w, h),
                    raster_square(5.0, 5.0, 15.0, 15.0, -1.0, w, h)))
    _same(g, pixel_ortho(w, h), None, 4)


def test_cyclic_bars():
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    for samples in (1, 4):
        _same(cyclic_bars(), cam, None, samples)


@settings(max_examples=examples_in_suite(10), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 20),
       kind=st.sampled_from(["perspective", "orthographic"]), samples=st.sampled_from([1, 4]))
def test_random_triangles(seed, n, kind, samples):
    cam = look_at((0.2, 0.1, 4.0), (0, 0, -1), fov=60, width=W, height=H, near=0.5,
                  kind=kind, ortho_height=6.0)
    _same(random_triangles(seed, n), cam, None, samples)


@settings(max_examples=examples_in_suite(10), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 5), cull=st.booleans(),
       samples=st.sampled_from([1, 4]))
def test_random_intersecting_cubes(seed, n, cull, samples):
    g = random_cubes(seed, n)
    cam = look_at((0.0, 0.5, 5.0), (0, 0, -2), fov=55, width=W, height=H, near=0.5)
    _same(g, cam, front_facing(g, cam) if cull else None, samples)
