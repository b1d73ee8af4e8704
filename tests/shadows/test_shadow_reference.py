"""The textbook reference casts shadow rays where the scene asks for shadows, and renderlab's
ray shadows match it."""

from __future__ import annotations

import numpy as np

import renderlab
from renderlab.reference.cache import load_reference, make_reference, reference_hash
from renderlab.scene.build import build_geometry
from tests.helpers import make_scene


def _scene(shadows, light_shadows=None):
    light = {"type": "point", "position": [0.7, 5.0, 0.4], "intensity": [9, 9, 9]}
    if light_shadows is not None:
        light["shadows"] = light_shadows
    return make_scene(
        [{"name": "floor", "shape": {"type": "plane", "size": [8, 8]}},
         {"name": "ball", "shape": {"type": "sphere", "subdivisions": 3},
          "transform": {"scale": 0.8, "translate": [0, 1.2, 0]}}],
        {"m": {"ka": [0.2, 0.2, 0.2], "kd": [0.7, 0.7, 0.7]}},
        [{"type": "ambient", "intensity": [1, 1, 1]}, light],
        {"type": "perspective", "origin": [0, 6, 6], "target": [0, 0, 0], "fov": 45},
        48, 36, render={"shadows": shadows, "samples": 16}, reference={"spp": 64})


def test_a_shadowed_scene_has_its_own_reference_and_an_unshadowed_one_keeps_its_hash():
    plain, ray, smap = _scene("none"), _scene("ray"), _scene("shadow_map")
    g = build_geometry(plain)
    assert reference_hash(ray, g) == reference_hash(smap, g)  # whether, not how
    assert reference_hash(ray, g) != reference_hash(plain, g)
    assert reference_hash(_scene("none", "ray"), g) == reference_hash(ray, g)
    assert reference_hash(_scene("ray", "none"), g) == reference_hash(plain, g)


def test_ray_shadows_match_the_textbook_reference_with_shadow_rays(tmp_path):
    scene = _scene("ray")
    result = renderlab.render(scene)
    ref = load_reference(make_reference(scene, result.geometry, tmp_path).path)
    plain_ref = load_reference(make_reference(_scene("none"), result.geometry, tmp_path,
                                              name="plain").path)
    shadow = (plain_ref.rgb - ref.rgb).max(axis=2) > 0.05
    assert shadow.sum() > 30                       # the reference has a shadow
    err = np.abs(result.image - ref.rgb).max(axis=2)
    # both box-filter 16 / 64 samples a pixel: only pixels an edge crosses differ
    assert np.median(err) < 1e-4 and np.median(err[shadow]) < 1e-4
    assert (err < 0.02).mean() > 0.97


def test_a_see_through_occluder_dims_the_light_as_in_the_reference(tmp_path):
    # a half-opaque pane over the floor: under it the light arrives halved, in renderlab's
    # shadow rays and in the reference's
    light = {"type": "point", "position": [0.3, 5.0, 0.2], "intensity": [9, 9, 9]}
    scene = make_scene(
        [{"name": "floor", "shape": {"type": "plane", "size": [8, 8]}, "material": "m"},
         {"name": "pane", "shape": {"type": "plane", "size": [1.5, 1.5]}, "material": "glass",
          "transform": {"translate": [0, 1.0, 0]}}],
        {"m": {"ka": [0.2, 0.2, 0.2], "kd": [0.7, 0.7, 0.7]},
         "glass": {"kd": [0.2, 0.5, 0.3], "opacity": 0.5}},
        [{"type": "ambient", "intensity": [1, 1, 1]}, light],
        {"type": "perspective", "origin": [0, 6, 6], "target": [0, 0, 0], "fov": 45},
        48, 36, render={"shadows": "ray", "samples": 16, "visibility": "abuffer"},
        reference={"spp": 64})
    result = renderlab.render(scene)
    plain = renderlab.render(scene.model_copy(update={"render": scene.render.model_copy(
        update={"shadows": "none"})}))
    ref = load_reference(make_reference(scene, result.geometry, tmp_path).path)
    err = np.abs(result.image - ref.rgb).max(axis=2)
    dimmed = np.abs(result.image - plain.image).max(axis=2) > 0.02
    assert dimmed.sum() > 40                 # the pane's half shadow on the floor
    # an opaque pane in the reference would be off by the other half of the light there
    assert np.median(err[dimmed]) < 5e-3 and np.median(err) < 1e-4
