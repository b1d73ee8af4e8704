"""Smooth objects: Mitsuba interpolates the vertex normals we pass (Phong shading per
pixel), and the two-sided flip is decided per face, as renderlab's shading does."""

import numpy as np
import pytest

from renderlab.reference.render import render_job
from renderlab.scene.camera import camera_from_config

from tests.helpers import make_geometry, make_scene, polygon_object, textbook

V = np.array([[-1.5, -1.0, 0.0], [1.5, -1.2, 0.0], [0.0, 1.4, 0.0]])
F = np.array([[0, 1, 2]])  # counter-clockwise seen from +z
# vertex normals: the third tilts past edge-on, away from a viewer on +z
N = np.array([[-0.5, -0.2, 0.8], [0.6, -0.1, 0.7], [0.0, 0.95, -0.3]])
N = N / np.linalg.norm(N, axis=1, keepdims=True)
LIGHTS = [{"type": "point", "position": [0.5, 0.8, 2.0], "intensity": [3.0, 3.0, 3.0]},
          {"type": "directional", "direction": [0.3, -0.5, -1.0], "intensity": [0.5, 0.5, 0.5]}]
MAT = {"kd": [0.7, 0.6, 0.5], "ks": [0.3, 0.3, 0.3], "shininess": 6.0, "ka": 0.0}


def _barycentric(p):
    a, b, c = V
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
    d20, d21 = v2 @ v0, v2 @ v1
    den = d00 * d11 - d01 * d01
    b1 = (d11 * d20 - d01 * d21) / den
    b2 = (d00 * d21 - d01 * d20) / den
    return np.stack([1 - b1 - b2, b1, b2], -1)


@pytest.mark.parametrize("eye_z", [4.0, -4.0], ids=["front", "back"])
def test_interpolated_normals_and_per_face_flip(eye_z):
    cam = {"type": "perspective", "origin": [0.2, 0.1, eye_z], "target": [0, 0, 0], "fov": 55}
    lights = [dict(l) for l in LIGHTS]
    if eye_z < 0:  # light the back side too
        lights[0]["position"] = [0.5, 0.8, -2.0]
        lights[1]["direction"] = [0.3, -0.5, 1.0]
    scene = make_scene([polygon_object(V, F, smooth=True)], {"m": MAT}, lights, cam, 40, 32)
    geo = make_geometry([(V, F, True, N, "m")])
    arrays, _ = render_job(scene, geo, pixel_centres=True)
    hit = arrays["object_id"] == 0
    assert hit.sum() > 200
    p = arrays["position"][hit].astype(np.float64)
    n = _barycentric(p) @ N
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    np.testing.assert_allclose(arrays["normal"][hit], n, atol=2e-5)
    c = camera_from_config(scene.camera, 40, 32)
    want = textbook(p, n, c.eye, MAT["kd"], MAT["ks"], MAT["shininess"], lights,
                    geo_normal=(0, 0, 1))
    if eye_z > 0:  # some shading normals face away from the eye, and are not flipped
        assert np.any(np.sum(n * (c.eye - p), -1) < 0)
    np.testing.assert_allclose(arrays["rgb"][hit], want, rtol=2e-4, atol=1e-5)
