"""Textbook references against the course's formula at pixel centres (1 spp, no jitter)."""

import numpy as np
import pytest

from renderlab.reference.render import render_job
from renderlab.scene.camera import camera_from_config

from tests.helpers import plane_hits, plane_scene, textbook

KD, KS, KA = (0.6, 0.5, 0.4), (0.5, 0.4, 0.3), (0.2, 0.3, 0.1)
POINT = {"type": "point", "position": [0.5, 2.0, 0.3], "intensity": [3.0, 2.5, 2.0]}
DIRECTIONAL = {"type": "directional", "direction": [-1.0, -2.0, -0.5], "intensity": [0.7, 0.8, 0.9]}


def _check(lights, material, specular="phong", ia=(0, 0, 0), kind="textbook", rtol=1e-4,
           **kw):
    scene_lights = list(lights) + ([{"type": "ambient", "intensity": list(ia)}] if any(ia) else [])
    scene, geo = plane_scene(scene_lights, material=material, render={"specular": specular},
                             reference={"kind": kind}, **kw)
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    p, hit = plane_hits(cam, (0, 0, 0), (0, 1, 0), half=2.0, center=(0, 0, 0),
                        axes=[(1, 0, 0), (0, 0, 1)])
    want = textbook(p, (0, 1, 0), cam.eye if cam.perspective else cam.forward,
                    material.get("kd", 0.5), material.get("ks", (0, 0, 0)),
                    material.get("shininess", 32.0), lights, cam.perspective, specular,
                    ia=ia, ka=material.get("ka", material.get("kd")))
    arrays, _ = render_job(scene, geo, pixel_centres=True, aovs=True)
    got = arrays["rgb"]
    np.testing.assert_array_equal(arrays["object_id"] == 0, hit)
    assert hit.sum() > 100
    err = np.abs(got[hit] - want[hit])
    assert np.all(err <= rtol * np.abs(want[hit]) + 1e-6), err.max()
    assert np.all(got[~hit] == 0)
    return got, want, hit


def test_diffuse_point_light():
    got, want, hit = _check([POINT], {"kd": list(KD), "ka": 0.0})
    assert want[hit].min() > 0.01  # lit everywhere: a real comparison


def test_diffuse_directional_light():
    _check([DIRECTIONAL], {"kd": list(KD), "ka": 0.0})


def test_ambient_uses_ka_not_kd():
    _check([POINT], {"kd": list(KD), "ka": list(KA)}, ia=(0.3, 0.2, 0.1))


@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_specular(specular):
    mat = {"kd": list(KD), "ks": list(KS), "shininess": 12.0, "ka": 0.0}
    light = {"type": "point", "position": [-0.4, 1.5, -0.6], "intensity": [3.0, 3.0, 3.0]}
    got, want, hit = _check([light, DIRECTIONAL], mat, specular)
    scene, _ = plane_scene([])
    cam = camera_from_config(scene.camera, 32, 24)
    p, _ = plane_hits(cam, (0, 0, 0), (0, 1, 0))
    diffuse = textbook(p, (0, 1, 0), cam.eye, KD, (0, 0, 0), 12.0, [light, DIRECTIONAL])
    assert (want - diffuse)[hit].max() > 0.1  # a real highlight is in view


def test_shininess_zero_means_spec_one_where_lit():
    mat = {"kd": list(KD), "ks": list(KS), "shininess": 0.0, "ka": 0.0}
    got, want, hit = _check([POINT, DIRECTIONAL], mat)
    assert want[hit].min() > np.sum(KS) / 3  # the specular term is there everywhere


def test_attenuation_forms():
    att = {"type": "point", "position": [0.5, 1.5, 0.3], "intensity": [3.0, 2.0, 1.0],
           "attenuation": [1.0, 0.5, 0.25]}
    lin = {"type": "point", "position": [-1.0, 1.0, 0.0], "intensity": [1.0, 1.0, 1.0],
           "attenuation": [0.0, 1.0, 0.0]}
    const = {"type": "point", "position": [1.0, 0.5, -1.0], "intensity": [0.2, 0.3, 0.4],
             "attenuation": [2.0, 0.0, 0.0]}
    mat = {"kd": list(KD), "ks": list(KS), "shininess": 8.0, "ka": 0.0}
    _check([att, lin, const], mat)


def test_orthographic_and_backside():
    cam = {"type": "orthographic", "origin": [0.2, -3.0, 1.0], "target": [0, 0, 0],
           "height": 3.0}
    # the camera is below the plane: two-sided lighting flips the normal toward it
    light = {"type": "point", "position": [0.3, -1.5, 0.2], "intensity": [2.0, 2.0, 2.0]}
    got, want, hit = _check([light], {"kd": list(KD), "ks": list(KS), "shininess": 5.0,
                                      "ka": 0.0}, camera=cam, width=40, height=24)
    assert want[hit].min() > 0.01
