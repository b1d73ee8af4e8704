"""Two interpenetrating triangles: the visible one switches at their intersection line."""

import numpy as np
import pytest

from renderlab.visibility import METHODS
from tests.helpers import interpenetrating_pair, look_at, mesh, raycast, tol


def _plane(p):
    n = np.cross(p[1] - p[0], p[2] - p[0])
    return n, n @ p[0]


@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_switch_at_intersection_line(kind):
    t1, t2 = interpenetrating_pair()
    g = mesh(np.vstack([t1, t2]), [[0, 1, 2], [3, 4, 5]])
    cam = look_at((0.3, 0.2, 6.0), (0, 0, 0), fov=50, width=96, height=80,
                  kind=kind, ortho_height=5.0)
    fb = METHODS["zbuffer"](g, cam, None, 1)
    prim = fb.prim[..., 0]

    # the analytic answer per pixel centre: each triangle alone, nearer depth wins
    ref = []
    for k in range(2):
        p, d, _, _ = raycast(mesh(g.vertices[3 * k:3 * k + 3], [[0, 1, 2]]), cam)
        ref.append(np.where(p[..., 0] >= 0, d[..., 0], np.inf))
    both = np.isfinite(ref[0]) & np.isfinite(ref[1])
    expect = np.where(ref[0] <= ref[1], 0, 1)

    # the intersection line of the two planes, projected to raster space
    (n1, d1), (n2, d2) = _plane(t1), _plane(t2)
    u = np.cross(n1, n2)
    p0 = np.linalg.solve(np.array([n1, n2, u]), np.array([d1, d2, 0.0]))
    ends = cam.to_raster(np.array([p0 - 5 * u, p0 + 5 * u]))[:, :2]
    a, b = ends
    jj, ii = np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5)
    dist = np.abs((b[0] - a[0]) * (ii - a[1]) - (b[1] - a[1]) * (jj - a[0])) / np.linalg.norm(b - a)

    assert both.sum() > 300
    assert (expect[both] == 0).sum() > 100 and (expect[both] == 1).sum() > 100
    wrong = both & (prim != expect)
    assert np.all(dist[wrong] < 1.0), dist[wrong]
    # and the analytic depth of the winner is what the buffer holds
    win = np.where(prim == 0, ref[0], ref[1])
    ok = both & ~wrong
    np.testing.assert_allclose(fb.depth[..., 0][ok], win[ok], rtol=tol.f32)
