"""Shadows of an area light from an object (``from_object``): the lamp never shadows its
own light (its sub-lights lie on its face), other objects still do."""

import dataclasses
import math

import numpy as np
import pytest

import renderlab
from renderlab.scene.build import build_geometry
from renderlab.config.schema import PointLight
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import light_table, material_table
from renderlab.shadows.stage import prepare_shadows
from tests.helpers import LAMP, LAMP_BOX as BOX, LAMP_CAMERA as LOW, LAMP_FLOOR as FLOOR
from tests.helpers import LAMP_H as H, LAMP_LIGHT as LIGHT, lit_plane_points, make_scene

MATERIALS = {"m": {"kd": [0.6, 0.5, 0.4], "ka": 0.0, "ks": [0.2, 0.2, 0.2],
                   "shininess": 8},
             "glow": {"kd": 0.0, "ka": 0.0, "emission": [c * math.pi for c in (3.0, 2.5, 2.0)]}}
HIGH = {"origin": [0.4, 5.0, 3.0], "target": [0.0, 1.0, 0.0], "fov": 45}


def _scene(objects, camera, shadows, **render):
    return make_scene(objects, MATERIALS, [LIGHT], camera, 40, 30,
                      render={"shading": "phong", "shadows": shadows, **render})


@pytest.mark.parametrize("camera", [LOW, HIGH])
@pytest.mark.parametrize("mode", ["ray", "shadow_map"])
def test_the_lamp_does_not_shadow_its_own_light(mode, camera):
    lit = renderlab.render(_scene([FLOOR, LAMP], camera, "none"))
    shadowed = renderlab.render(_scene([FLOOR, LAMP], camera, mode))
    floor = lit.object_id == 0
    assert lit.image[floor].max() > 0.1
    np.testing.assert_allclose(shadowed.image, lit.image, rtol=0, atol=1e-12)
    assert shadowed.stats["shadows"]["lights[0]"]["samples_shadowed"] == 0


@pytest.mark.parametrize("mode", ["ray", "shadow_map"])
def test_an_occluder_between_still_shadows(mode):
    scene = _scene([FLOOR, LAMP, BOX], LOW, mode)
    lit = renderlab.render(_scene([FLOOR, LAMP, BOX], LOW, "none"))
    shadowed = renderlab.render(scene)
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    p, _ = lit_plane_points(cam)
    floor = (shadowed.object_id == 0) & (shadowed.alpha == 1.0)
    # nearest the origin, the box hides all of the lamp: no light at all
    r = np.where(floor, np.hypot(p[..., 0], p[..., 2]), np.inf)
    i, j = np.unravel_index(np.argmin(r), r.shape)
    assert r[i, j] < 0.1 and lit.image[i, j].max() > 0.1
    assert shadowed.image[i, j].max() <= 0.02 * lit.image[i, j].max()
    assert (shadowed.image <= lit.image + 1e-7).all()
    # a penumbra too: partly lit floor beside the umbra
    part = floor & (shadowed.image[..., 0] > 0.2 * lit.image[..., 0]) & \
        (shadowed.image[..., 0] < 0.8 * lit.image[..., 0])
    assert part.sum() > 5


@pytest.mark.parametrize("mode", ["ray", "shadow_map"])
def test_the_source_objects_faces_let_its_light_through(mode):
    """The rule itself, seen with a source above the lamp (where the lamp does stand
    between): the group of the lamp's light passes through the lamp's faces, the same
    source held against the lamp is hidden by it under the lamp and nowhere else."""
    scene = _scene([FLOOR, LAMP], LOW, mode)
    g = build_geometry(scene)
    mats = material_table(scene.materials, g.material_names)
    shadows, ran, _ = prepare_shadows(scene, g, mats, [True])
    assert ran and shadows.groups[0].source == 1
    above = light_table([PointLight(type="point", position=(0.0, H + 1.0, 0.0),
                                    intensity=5.0)])
    group = dataclasses.replace(shadows.groups[0], lights=above)
    x, z = np.meshgrid(np.linspace(-2, 2, 21), np.linspace(-1.5, 1.5, 15))
    pts = np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()])
    up = np.tile([0.0, 1.0, 0.0], (len(pts), 1))
    own = np.zeros(len(pts), np.int32)         # a floor face, of the floor (object 0)
    frames = (pts, up, up, own, own, np.ones(len(pts), np.bool_))
    vis = shadows.visibility(group, frames)[0]
    held = shadows.visibility(dataclasses.replace(group, source=-1), frames)[0]
    # the lamp's shadow from 1 above it: the lamp scaled by 3 about the source
    under = (np.abs(pts[:, 0]) < 1.5 * 0.95) & (np.abs(pts[:, 2]) < 0.75 * 0.95)
    beside = (np.abs(pts[:, 0]) > 1.5 * 1.05) | (np.abs(pts[:, 2]) > 0.75 * 1.05)
    assert under.sum() > 20 and beside.sum() > 20
    assert (vis == 1.0).all()
    assert (held[under] < 0.5).all() and (held[beside] == 1.0).all()
