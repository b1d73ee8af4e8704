"""Registration: Mitsuba's pixel-centre rays hit what CameraModel.to_raster predicts.

Perspective (fov_axis x and y) and orthographic cameras, non-square images, a tilted
camera and rotated objects. The AOV depth is the textbook z (distance along forward).
"""

import numpy as np
import pytest

from renderlab.reference.render import render_job
from renderlab.scene.camera import camera_from_config
from renderlab.scene.transform import rotation_matrix

from tests.helpers import make_geometry, make_scene, pixel_rays, plane_hits, polygon_object, quad

CAMERAS = {
    "persp_y_wide": ({"type": "perspective", "origin": [1.0, 2.0, 4.0], "target": [0, 0, 0],
                      "up": [0.2, 1.0, 0.1], "fov": 50, "fov_axis": "y"}, 40, 24),
    "persp_x_tall": ({"type": "perspective", "origin": [-1.5, 1.0, 3.5], "target": [0.2, 0, 0],
                      "fov": 60, "fov_axis": "x"}, 24, 40),
    "ortho_wide": ({"type": "orthographic", "origin": [0.5, 3.0, 3.0], "target": [0, 0, 0],
                    "up": [0.0, 1.0, -0.3], "height": 3.0}, 40, 24),
    "ortho_tall": ({"type": "orthographic", "origin": [-2.0, 1.0, 3.0], "target": [0, 0.2, 0],
                    "height": 4.0}, 24, 40),
}

ROT = rotation_matrix([1.0, 0.3, -0.2], 35.0)


def _tilted_plane():
    v, f = quad(3.0)
    return v @ ROT.T, f


@pytest.mark.parametrize("name", list(CAMERAS))
def test_positions_land_on_pixel_centres(name):
    cam_cfg, w, h = CAMERAS[name]
    v, f = _tilted_plane()
    scene = make_scene([polygon_object(v, f)], {"m": {}}, [], cam_cfg, w, h)
    geo = make_geometry([(v, f, False, None, "m")])
    cam = camera_from_config(scene.camera, w, h)
    arrays, _ = render_job(scene, geo, pixel_centres=True)
    hit = arrays["object_id"] == 0
    assert 0.1 * w * h < hit.sum() < w * h  # plane edges in view: a silhouette to register
    pos = arrays["position"].astype(np.float64)
    raster = cam.to_raster(pos[hit])
    jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    np.testing.assert_allclose(raster[:, 0], jj[hit], atol=2e-3)
    np.testing.assert_allclose(raster[:, 1], ii[hit], atol=2e-3)
    # closed form: hit mask and textbook z of the pixel-centre rays
    n = ROT @ [0.0, 1.0, 0.0]
    p, want_hit = plane_hits(cam, (0, 0, 0), n, half=1.5, center=(0, 0, 0),
                             axes=[ROT @ [1.0, 0, 0], ROT @ [0, 0, 1.0]])
    np.testing.assert_array_equal(hit, want_hit)
    z = (p - cam.eye) @ cam.forward
    np.testing.assert_allclose(arrays["depth"][hit], z[hit], rtol=1e-5)
    np.testing.assert_allclose(arrays["depth"][hit], raster[:, 2], rtol=1e-5)
    assert np.all(np.isinf(arrays["depth"][~hit]))


@pytest.mark.parametrize("name", ["persp_x_tall", "ortho_wide"])
def test_tiny_object_lands_on_predicted_pixel(name):
    cam_cfg, w, h = CAMERAS[name]
    scene0 = make_scene([polygon_object(*quad())], {"m": {}}, [], cam_cfg, w, h)
    cam = camera_from_config(scene0.camera, w, h)
    i0, j0 = 7, 17 if w > 30 else 5
    o, d = pixel_rays(cam)
    target = o[i0, j0] + 3.0 * d[i0, j0]
    np.testing.assert_allclose(cam.to_raster(target[None])[0, :2], [j0 + 0.5, i0 + 0.5],
                               atol=1e-9)
    # a rotated square facing the camera, 0.6 pixel across, centred on the target point
    px = 2 * cam.half_height / h * (3.0 * (d[i0, j0] @ cam.forward) if cam.perspective else 1)
    r = rotation_matrix(cam.forward, 30.0)
    s = 0.3 * px
    corners = np.array([[-s, -s], [s, -s], [s, s], [-s, s]])
    v = target + corners[:, :1] * (r @ cam.right) + corners[:, 1:] * (r @ cam.up)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    back, bf = quad(20.0, y=-5.0)
    scene = make_scene([polygon_object(back, bf), polygon_object(v, f)], {"m": {}}, [],
                       cam_cfg, w, h)
    geo = make_geometry([(back, bf, False, None, "m"), (v, f, False, None, "m")])
    arrays, _ = render_job(scene, geo, pixel_centres=True)
    ids = arrays["object_id"]
    assert list(zip(*np.nonzero(ids == 1))) == [(i0, j0)]
    np.testing.assert_allclose(arrays["position"][i0, j0], target, atol=1e-4)
