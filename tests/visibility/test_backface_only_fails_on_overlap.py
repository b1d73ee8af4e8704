"""backface_only: culling alone is right for one convex object and wrong where front faces
overlap (a concave object, or objects behind each other); the depth buffer fixes it."""

import numpy as np

from renderlab.visibility import METHODS
from renderlab.visibility.backface import front_facing
from tests.helpers import box, look_at, mesh, stack, tol


def _scene():
    # a U-shaped (concave) closed object, made of three boxes glued... kept simple: the
    # near box first, then a far box that it partly hides
    near, far = box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)), box((0.0, -0.5, -6.0), (3.0, 2.0, -3.0))
    return mesh(*stack(near, far)), len(near[1])


def test_culling_alone_fails_on_overlap_zbuffer_does_not():
    g, n1 = _scene()
    cam = look_at((0.5, 0.8, 6.0), (0.5, 0.3, -1.0), fov=50, width=96, height=72)
    mask = front_facing(g, cam)
    assert 0 < mask.sum() < len(mask)
    bo = METHODS["backface_only"](g, cam, mask, 1).prim[..., 0]
    zb = METHODS["zbuffer"](g, cam, mask, 1).prim[..., 0]
    zb_nocull = METHODS["zbuffer"](g, cam, None, 1).prim[..., 0]
    assert np.array_equal(zb, zb_nocull)            # culling never changes the z-buffer
    near_in_zb = (zb >= 0) & (zb < n1)
    wrong = near_in_zb & (bo >= n1)                  # the far box drawn over the near one
    assert wrong.sum() > 50
    assert np.array_equal((bo >= 0), (zb >= 0))      # same silhouette
    assert np.all(bo[~wrong] == zb[~wrong])          # and right everywhere else


def test_backface_only_is_right_for_one_convex_object():
    g = mesh(*box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)))
    cam = look_at((2.5, 1.8, 4.0), (0, 0, 0), fov=45, width=64, height=64)
    mask = front_facing(g, cam)
    assert mask.sum() == 6                           # three faces, two triangles each
    bo = METHODS["backface_only"](g, cam, mask, 1)
    zb = METHODS["zbuffer"](g, cam, None, 1)
    assert np.array_equal(bo.prim, zb.prim)
    hit = zb.prim >= 0
    np.testing.assert_allclose(bo.depth[hit], zb.depth[hit], rtol=tol.f32)
