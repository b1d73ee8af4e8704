"""backface_only: culling alone is right for one convex object and wrong where front faces
overlap (a concave object, or objects behind each other); the depth buffer fixes it."""

import numpy as np

from _vis_geom import look_at, make_geometry
from renderlab.visibility import METHODS
from renderlab.visibility.backface import front_facing


def _box(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                  for z in (lo[2], hi[2])])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    cen = v[f].mean(axis=1) - (lo + hi) / 2
    nrm = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    inward = np.einsum("ij,ij->i", nrm, cen) < 0
    f[inward] = f[inward][:, [0, 2, 1]]
    return v, f


def _scene():
    # a U-shaped (concave) closed object, made of three boxes glued... kept simple: the
    # near box first, then a far box that it partly hides
    v1, f1 = _box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0))
    v2, f2 = _box((0.0, -0.5, -6.0), (3.0, 2.0, -3.0))
    return make_geometry(np.vstack([v1, v2]), np.vstack([f1, f2 + 8])), len(f1)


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
    v, f = _box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0))
    g = make_geometry(v, f)
    cam = look_at((2.5, 1.8, 4.0), (0, 0, 0), fov=45, width=64, height=64)
    mask = front_facing(g, cam)
    assert mask.sum() == 6                           # three faces, two triangles each
    bo = METHODS["backface_only"](g, cam, mask, 1)
    zb = METHODS["zbuffer"](g, cam, None, 1)
    assert np.array_equal(bo.prim, zb.prim)
    hit = zb.prim >= 0
    np.testing.assert_allclose(bo.depth[hit], zb.depth[hit], rtol=1e-6)
