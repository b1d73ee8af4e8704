"""kind: physical (Mitsuba's path tracer): a lone plane has only direct light, so the pi
scaling of the emitters must reproduce the course's numbers exactly."""

import numpy as np
import pytest

from renderlab.errors import RenderlabError
from renderlab.reference.render import render_job
from renderlab.scene.camera import camera_from_config

from tests.helpers import plane_hits, plane_scene, textbook

POINT = {"type": "point", "position": [0.5, 2.0, 0.3], "intensity": [3.0, 2.5, 2.0]}
POINT4 = {"type": "point", "position": [-0.5, 1.0, 0.3], "intensity": [3.0, 2.5, 2.0],
          "attenuation": [0.0, 0.0, 4.0]}
DIRECTIONAL = {"type": "directional", "direction": [-1.0, -2.0, -0.5], "intensity": [0.7, 0.8, 0.9]}


@pytest.mark.parametrize("light", [POINT, POINT4, DIRECTIONAL], ids=["point", "point_a2", "dir"])
@pytest.mark.parametrize("material", [
    {"kd": [0.6, 0.5, 0.4]},                                          # built-in diffuse
    {"kd": [0.6, 0.5, 0.4], "ks": [0.5, 0.4, 0.3], "shininess": 10.0},  # the textbook BSDF
])
def test_physical_plane_matches_textbook(material, light):
    # one light: the path tracer picks one emitter at random per vertex, which is only
    # deterministic (exact at 1 spp) when there is a single one
    lights = [light]
    scene, geo = plane_scene(lights, material=material, reference={"kind": "physical"})
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    p, hit = plane_hits(cam, (0, 0, 0), (0, 1, 0), half=2.0, center=(0, 0, 0),
                        axes=[(1, 0, 0), (0, 0, 1)])
    want = textbook(p, (0, 1, 0), cam.eye, material["kd"], material.get("ks", (0, 0, 0)),
                    material.get("shininess", 32.0), lights)
    arrays, info = render_job(scene, geo, pixel_centres=True, aovs=False)
    got = arrays["rgb"]
    assert hit.sum() > 100
    np.testing.assert_allclose(got[hit], want[hit], rtol=1e-4, atol=1e-6)


def test_physical_rejects_non_inverse_square():
    light = dict(POINT, attenuation=[1.0, 0.5, 0.25])
    scene, geo = plane_scene([light], reference={"kind": "physical"}, width=8, height=6)
    with pytest.raises(RenderlabError, match="attenuation"):
        render_job(scene, geo, pixel_centres=True, aovs=False)
