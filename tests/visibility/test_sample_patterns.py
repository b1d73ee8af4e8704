"""``render.sample_pattern``: the stratified and Halton offsets lie inside the pixel and are
the same every run, every visibility method samples them (all still agree with the depth
buffer sample by sample), and the chosen pattern is the one the buffers carry."""

import numpy as np
import pytest

from renderlab.raster.samples import SUPPORTED_SAMPLES, sample_offsets
from renderlab.registry import VISIBILITY
from tests.helpers import cyclic_bars, look_at, random_cubes, random_triangles
from tests.visibility.test_every_method import implementations, solving_methods

W, H = 24, 18


@pytest.mark.parametrize("pattern", ["stratified", "halton"])
@pytest.mark.parametrize("samples", SUPPORTED_SAMPLES)
def test_offsets_inside_the_pixel_distinct_and_reproducible(pattern, samples):
    off = sample_offsets(samples, pattern)
    assert off.shape == (samples, 2)
    assert (off >= 0).all() and (off < 1).all()
    assert len({tuple(p) for p in off}) == samples
    assert sample_offsets(samples, pattern).tobytes() == off.tobytes()


@pytest.mark.parametrize("samples", [4, 8, 16, 32, 64])
def test_stratified_keeps_one_point_per_grid_cell(samples):
    grid = sample_offsets(samples, "grid")
    nx, ny = len(np.unique(grid[:, 0])), len(np.unique(grid[:, 1]))
    cells = {(int(x * nx), int(y * ny)) for x, y in sample_offsets(samples, "stratified")}
    assert cells == {(int(x * nx), int(y * ny)) for x, y in grid}


def test_halton_is_the_radical_inverse_in_bases_2_and_3():
    # independent truth: the first Halton points written out by hand
    expect = [(1 / 2, 1 / 3), (1 / 4, 2 / 3), (3 / 4, 1 / 9), (1 / 8, 4 / 9)]
    np.testing.assert_allclose(sample_offsets(4, "halton"), expect, rtol=0, atol=1e-15)


def test_bogus_pattern_is_refused():
    with pytest.raises(ValueError, match="sample pattern"):
        sample_offsets(4, "bogus")


def _check(geometry, camera, samples, pattern):
    ref = VISIBILITY["zbuffer"](geometry, camera, None, samples, pattern=pattern)
    np.testing.assert_array_equal(ref.offsets, sample_offsets(samples, pattern))
    hit = ref.prim >= 0
    for name in solving_methods():
        method = VISIBILITY[name]
        for options in implementations(method):
            kw = dict(options, pattern=pattern)
            if "face_opacity" in method.needs:
                kw["opacity"] = None
            fb = method(geometry, camera, None, samples, **kw)
            bad = fb.prim != ref.prim
            assert not bad.any(), (f"{name} {options} {pattern}: {bad.sum()} samples differ "
                                   f"from the depth buffer")
            np.testing.assert_array_equal(fb.depth, ref.depth, err_msg=f"{name} {options}")
            np.testing.assert_array_equal(fb.bary[hit], ref.bary[hit],
                                          err_msg=f"{name} {options}")
            np.testing.assert_array_equal(fb.offsets, ref.offsets)
    return ref


@pytest.mark.parametrize("pattern", ["stratified", "halton"])
@pytest.mark.parametrize("samples", [1, 4])
def test_every_method_agrees_on_the_pattern(pattern, samples):
    cam = look_at((0.2, 0.1, 4.0), (0, 0, -1), fov=60, width=W, height=H, near=0.5)
    ref = _check(random_triangles(7, 12), cam, samples, pattern)
    grid = VISIBILITY["zbuffer"](random_triangles(7, 12), cam, None, samples)
    assert (ref.prim != grid.prim).any()     # the pattern moved the samples
    cam = look_at((0.0, 0.5, 5.0), (0, 0, -2), fov=55, width=W, height=H, near=0.5)
    _check(random_cubes(3, 3), cam, samples, pattern)
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    _check(cyclic_bars(), cam, samples, pattern)
