"""The depth buffer on two overlapping axis-aligned squares: exact pixel counts."""

import numpy as np
import pytest

from renderlab.visibility import METHODS
from tests.helpers import mesh, pixel_ortho, raster_square, raster_to_world, stack

W = H = 64


def _square(x0, y0, x1, y1, z):
    """Two CCW (seen from +z) triangles of the raster-space square [x0,x1] x [y0,y1]."""
    return raster_square(x0, y0, x1, y1, z, W, H)


def _scene(first, second):
    return mesh(*stack(first, second))


def _ids(fb):
    """Face index -> square index (0 for faces 0, 1; 1 for faces 2, 3); -1 for none."""
    p = fb.prim[..., 0]
    return np.where(p >= 0, p // 2, -1)


@pytest.mark.parametrize("near_first", [True, False])
def test_two_squares_exact_counts(near_first):
    far = _square(8, 8, 40, 40, z=-20.0)      # depth 30 (eye at z = 10)
    near = _square(24, 24, 56, 56, z=-5.0)    # depth 15
    g = _scene(near, far) if near_first else _scene(far, near)
    fb = METHODS["zbuffer"](g, pixel_ortho(W, H), None, 1)
    ids = _ids(fb)
    near_id, far_id = (0, 1) if near_first else (1, 0)
    assert (ids == near_id).sum() == 32 * 32
    assert (ids == far_id).sum() == 32 * 32 - 16 * 16
    assert (ids == -1).sum() == W * H - (2 * 32 * 32 - 16 * 16)
    # the exact regions and depths
    jj, ii = np.meshgrid(np.arange(W), np.arange(H))
    in_near = (jj >= 24) & (jj < 56) & (ii >= 24) & (ii < 56)
    in_far = (jj >= 8) & (jj < 40) & (ii >= 8) & (ii < 40)
    assert np.all((ids == near_id) == in_near)
    assert np.all((ids == far_id) == (in_far & ~in_near))
    d = fb.depth[..., 0]
    assert np.all(d[in_near] == 15.0)
    assert np.all(d[in_far & ~in_near] == 30.0)
    assert np.all(np.isinf(d[~in_far & ~in_near]))
    assert fb.stats["samples_visible"] == 2 * 32 * 32 - 16 * 16


def test_two_squares_fractional_edges():
    # corners off the pixel grid: a pixel belongs to a square iff its centre is inside
    near = _square(10.3, 12.7, 33.2, 30.1, z=-1.0)
    far = _square(20.6, 5.4, 50.9, 44.45, z=-3.0)
    g = _scene(far, near)
    fb = METHODS["zbuffer"](g, pixel_ortho(W, H), None, 1)
    ids = _ids(fb)
    c = np.arange(W) + 0.5
    cx, cy = np.meshgrid(c, c)
    in_near = (cx > 10.3) & (cx < 33.2) & (cy > 12.7) & (cy < 30.1)
    in_far = (cx > 20.6) & (cx < 50.9) & (cy > 5.4) & (cy < 44.45)
    assert np.all((ids == 1) == in_near)
    assert np.all((ids == 0) == (in_far & ~in_near))
    assert (ids == 1).sum() == 23 * 17
    assert (ids == 0).sum() == 30 * 39 - (33 - 21) * 17


def test_backface_only_draws_in_submitted_order():
    far = _square(8, 8, 40, 40, z=-20.0)
    near = _square(24, 24, 56, 56, z=-5.0)
    g = _scene(near, far)                      # the farther square is drawn last
    fb = METHODS["backface_only"](g, pixel_ortho(W, H), None, 1)
    ids = _ids(fb)
    assert (ids == 1).sum() == 32 * 32          # far square complete: culling alone fails
    assert (ids == 0).sum() == 32 * 32 - 16 * 16
    zb = METHODS["zbuffer"](g, pixel_ortho(W, H), None, 1)
    assert (_ids(zb) == 0).sum() == 32 * 32


def test_front_mask_culls():
    far = _square(8, 8, 40, 40, z=-20.0)
    near = _square(24, 24, 56, 56, z=-5.0)
    g = _scene(near, far)
    mask = np.array([False, False, True, True])
    for name in ("zbuffer", "backface_only"):
        fb = METHODS[name](g, pixel_ortho(W, H), mask, 1)
        ids = _ids(fb)
        assert (ids == 1).sum() == 32 * 32 and (ids == 0).sum() == 0
        assert fb.stats["culled"] == 2


def test_both_windings_are_rasterized():
    v, f = _square(8, 8, 40, 40, z=-5.0)
    g = mesh(v, f[:, [0, 2, 1]])       # clockwise: a back face, but no mask
    fb = METHODS["zbuffer"](g, pixel_ortho(W, H), None, 1)
    assert (fb.prim >= 0).sum() == 32 * 32


def test_empty_and_degenerate():
    g = mesh(np.zeros((0, 3)), np.zeros((0, 3), int))
    fb = METHODS["zbuffer"](g, pixel_ortho(W, H), None, 1)
    assert fb.prim.shape == (H, W, 1) and np.all(fb.prim == -1) and np.all(np.isinf(fb.depth))
    # a zero-area triangle (collinear in screen space) covers nothing
    v = raster_to_world([[4.5, 4.5], [20.5, 20.5], [40.5, 40.5]], W, H, -1.0)
    fb = METHODS["zbuffer"](mesh(v, [[0, 1, 2]]), pixel_ortho(W, H), None, 1)
    assert np.all(fb.prim == -1) and fb.stats["empty"] == 1 and fb.stats["rasterized"] == 0
