"""``materials.<m>.emission``: a surface's own light, seen by the camera, lighting nothing."""

from __future__ import annotations

import numpy as np
import pytest

import renderlab
from tests.helpers import make_scene


def _scene(emission, **render):
    return make_scene(
        [{"name": "floor", "shape": {"type": "plane", "size": [8, 8]}, "material": "floor"},
         {"name": "lamp", "shape": {"type": "cube"}, "material": "lamp",
          "transform": {"scale": 0.4, "translate": [0, 1.0, 0]}}],
        {"floor": {"kd": [0.6, 0.6, 0.6]}, "lamp": {"kd": [0.2, 0.2, 0.2],
                                                     "emission": emission}},
        [{"type": "ambient", "intensity": [0.1, 0.1, 0.1]},
         {"type": "point", "position": [1.5, 4, 1], "intensity": [9, 9, 9]}],
        {"type": "perspective", "origin": [0, 4, 5], "target": [0, 0.5, 0]}, 48, 36,
        render=render)


@pytest.mark.parametrize("render", [{}, {"shading": "gouraud", "samples": 4},
                                    {"shading": "flat", "shadows": "ray"},
                                    {"visibility": "abuffer", "samples": 4}])
def test_emission_adds_to_the_lamp_and_nowhere_else(render):
    e = np.array([3.0, 2.0, 1.0])
    lit = renderlab.render(_scene(e.tolist(), **render))
    dark = renderlab.render(_scene([0, 0, 0], **render))
    prim = lit.fragments.prim
    obj = np.where(prim >= 0, lit.geometry.face_object[np.maximum(prim, 0)], -1)
    inside = (obj == 1).all(axis=2)           # every sample of the pixel sees the lamp
    assert inside.sum() > 20
    # a fully covered lamp pixel gains exactly the emission; every other pixel nothing
    np.testing.assert_allclose(lit.image[inside] - dark.image[inside],
                               np.broadcast_to(e, (inside.sum(), 3)), rtol=1e-6)
    far = ~_grow(lit.object_id == 1)
    np.testing.assert_array_equal(lit.image[far], dark.image[far])


def _grow(mask):
    out = mask.copy()
    for axis in (0, 1):
        for step in (1, -1):
            out |= np.roll(mask, step, axis=axis)
    return out


def test_emission_matches_the_textbook_reference(tmp_path):
    from renderlab.reference.cache import load_reference, make_reference

    scene = _scene([3.0, 2.0, 1.0], samples=16)
    result = renderlab.render(scene)
    ref = load_reference(make_reference(scene, result.geometry, tmp_path).path)
    err = np.abs(result.image - ref.rgb).max(axis=2)
    assert np.median(err) < 1e-4 and (err < 0.05).mean() > 0.97


def test_a_negative_emission_names_the_place():
    from renderlab.config.loader import SceneError, scene_from_dict

    with pytest.raises(SceneError) as err:
        scene_from_dict({"image": {"width": 8, "height": 6},
                         "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
                         "materials": {"m": {"emission": [1, -0.5, 0]}},
                         "objects": [{"shape": {"type": "sphere"}, "material": "m"}]})
    assert "materials.m.emission" in str(err.value)
