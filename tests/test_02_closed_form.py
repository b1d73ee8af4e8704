"""Closed-form pixel values at pixel centres through the whole pipeline.

A plane under a point light (ambient + diffuse + specular, orthographic and perspective
cameras, two attenuation forms) and under a directional light; relative error < 1e-5.
"""

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict

KA, KD, KS, N_SHINE, IA = 0.5, 0.6, 0.3, 10.0, 0.1


def _scene(camera, lights, specular="phong", size=(24, 16)):
    return scene_from_dict({
        "image": {"width": size[0], "height": size[1]},
        "camera": camera,
        "materials": {"m": {"ka": KA, "kd": KD, "ks": KS, "shininess": N_SHINE}},
        "objects": [{"shape": {"type": "plane", "size": [40, 40]}, "material": "m"}],
        "lights": [{"type": "ambient", "intensity": IA}] + lights,
        "render": {"shading": "phong", "specular": specular},
    })


def _pixel_points(cam):
    """World points where the pixel-centre rays meet the plane y = 0, and view vectors."""
    h, w = cam.height, cam.width
    xn = ((np.arange(w) + 0.5) / w) * 2 - 1
    yn = 1 - ((np.arange(h) + 0.5) / h) * 2
    X, Y = np.meshgrid(xn, yn)
    if cam.perspective:
        d = (cam.forward + X[..., None] * cam.half_width * cam.right
             + Y[..., None] * cam.half_height * cam.up)
        t = -cam.eye[1] / d[..., 1]
        p = cam.eye + t[..., None] * d
        to_eye = cam.eye - p
    else:
        o = cam.eye + X[..., None] * cam.half_width * cam.right + Y[..., None] * cam.half_height * cam.up
        t = -o[..., 1] / cam.forward[1]
        p = o + t[..., None] * cam.forward
        to_eye = np.broadcast_to(-cam.forward, p.shape)
    v = to_eye / np.linalg.norm(to_eye, axis=-1, keepdims=True)
    return p, v


def _closed_form(p, v, lights, specular, ks=KS):
    n = np.array([0.0, 1.0, 0.0])
    out = np.full(p.shape[:2], IA * KA)
    for light in lights:
        if light["type"] == "point":
            to_l = np.asarray(light["position"]) - p
            d = np.linalg.norm(to_l, axis=-1)
            L = to_l / d[..., None]
            a0, a1, a2 = light.get("attenuation", [0, 0, 1])
            fatt = 1.0 / (a0 + a1 * d + a2 * d * d)
        else:
            L = -np.asarray(light["direction"], float)
            L = np.broadcast_to(L / np.linalg.norm(L), p.shape)
            fatt = 1.0
        ndl = L @ n
        if specular == "phong":
            r = 2 * ndl[..., None] * n - L
            s = np.maximum(np.sum(r * v, axis=-1), 0) ** N_SHINE
        else:
            hv = L + v
            hv /= np.linalg.norm(hv, axis=-1, keepdims=True)
            s = np.maximum(hv @ n, 0) ** N_SHINE
        s = np.where(ndl > 0, s, 0.0)
        out += fatt * light["intensity"] * (KD * np.maximum(ndl, 0) + ks * s)
    return out


ORTHO = {"type": "orthographic", "origin": [0.2, 5, 0.1], "target": [0.2, 0, 0.1],
         "up": [0, 0, -1], "height": 3}
PERSP = {"type": "perspective", "origin": [0.5, 3, 4], "target": [0, 0, 0], "fov": 40}
POINT = {"type": "point", "position": [0.3, 2.0, 0.4], "intensity": 5.0}
POINT_ATT = {"type": "point", "position": [-0.5, 1.5, 0.8], "intensity": 3.0,
             "attenuation": [1.0, 0.5, 0.25]}
DIRECTIONAL = {"type": "directional", "direction": [-1, -2, -0.5], "intensity": 0.7}


@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("lights", [[POINT], [POINT_ATT], [DIRECTIONAL], [POINT, DIRECTIONAL]],
                         ids=["point", "point-att", "directional", "both"])
@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_plane_matches_closed_form(camera, lights, specular):
    result = renderlab.render(_scene(camera, lights, specular))
    p, v = _pixel_points(result.camera)
    expect = _closed_form(p, v, lights, specular)
    got = result.image[..., 0]
    assert (result.object_id == 0).all()
    rel = np.abs(got - expect) / np.abs(expect)
    assert rel.max() < 1e-5, f"max relative error {rel.max():.3g}"


def test_depth_channel_is_view_depth():
    result = renderlab.render(_scene(PERSP, [POINT]))
    p, _ = _pixel_points(result.camera)
    expect = (p - result.camera.eye) @ result.camera.forward
    assert np.allclose(result.depth, expect, rtol=1e-5)
