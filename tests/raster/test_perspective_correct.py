"""Perspective-correct depth and barycentrics at pixel centres vs ray-triangle hits."""

import numpy as np
import pytest

from renderlab.visibility import METHODS
from tests.helpers import look_at, mesh, raycast, tol


@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_depth_and_barycentrics_match_ray_casting(kind):
    # strongly tilted triangles: screen-linear interpolation would be visibly wrong
    v = np.array([[-2.0, -1.0, -1.5], [2.5, -1.2, -9.0], [0.0, 2.0, -3.0],
                  [-3.0, 1.5, -12.0], [-0.5, -2.5, -2.5], [-2.8, -2.0, -6.0]])
    g = mesh(v, [[0, 1, 2], [3, 4, 5]])
    cam = look_at((0.2, 0.1, 1.0), (0.0, 0.0, -4.0), fov=75, width=72, height=60, near=0.5,
                  far=40.0, kind=kind, ortho_height=6.0)
    fb = METHODS["zbuffer"](g, cam, None, 1)
    prim, depth, bary, margin = raycast(g, cam)
    got = fb.prim[..., 0]
    same = (got == prim[..., 0]) & (got >= 0)
    assert same.sum() > 400
    assert np.all((np.abs(margin[..., 0]) < tol.edge)[got != prim[..., 0]])
    np.testing.assert_allclose(fb.depth[..., 0][same], depth[..., 0][same], rtol=tol.f32)
    np.testing.assert_allclose(fb.bary[..., 0, :][same], bary[..., 0, :][same], atol=tol.f32)
    if kind == "perspective":
        # screen-space (affine) barycentrics would differ by far more than the tolerance
        from renderlab.raster.setup import prepare
        t = prepare(g, cam, None, 1)
        i, j = np.argwhere(same & (got == 0))[len(np.argwhere(same & (got == 0))) // 2]
        a, b, c = (t.scr[k, :2] for k in g.faces[0])
        p = np.array([j + 0.5, i + 0.5])
        m = np.column_stack([b - a, c - a])
        affine = np.linalg.solve(m, p - a)
        assert np.abs(affine - bary[i, j, 0]).max() > 1e-2


def test_bary_reconstructs_the_world_point():
    v = np.array([[-1.0, -1.0, -2.0], [3.0, -0.5, -7.0], [-0.5, 2.0, -4.0]])
    g = mesh(v, [[0, 1, 2]])
    cam = look_at((0.0, 0.0, 0.0), (0.2, 0.1, -1.0), fov=70, width=48, height=48, near=0.5)
    fb = METHODS["zbuffer"](g, cam, None, 1)
    hit = fb.prim[..., 0] == 0
    b = fb.bary[..., 0, :][hit].astype(np.float64)
    pts = (1 - b.sum(1))[:, None] * v[0] + b[:, :1] * v[1] + b[:, 1:] * v[2]
    depth_from_bary = (pts - cam.eye) @ cam.forward
    np.testing.assert_allclose(fb.depth[..., 0][hit], depth_from_bary, rtol=tol.f32)
    # and the point lies on the pixel's ray: it projects back to the pixel centre
    ii, jj = np.nonzero(hit)
    r = cam.to_raster(pts)
    np.testing.assert_allclose(r[:, 0], jj + 0.5, atol=1e-4)
    np.testing.assert_allclose(r[:, 1], ii + 0.5, atol=1e-4)
