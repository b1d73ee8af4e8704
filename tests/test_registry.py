"""A method is one file plus one registry line: toy methods registered here, and nowhere else,
validate, plan, render and show in ``--help``.

The expected images come from other code paths: the toy visibility method (the depth buffer
with one object hidden) must equal the depth buffer on the scene without that object, and
the toy shading method (unlit albedo) must equal flat shading under a unit ambient light
alone (``I = Ia * Ka`` with ``Ka = Kd``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict
from renderlab.errors import SceneError
from renderlab.registry import SHADING, VISIBILITY, Method, MethodOptions

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "configs" / "depth-buffer-s1-s2.yaml"


class HideOptions(MethodOptions):
    """``render.hide_object``."""

    drop: int = -1


def hide_object(geometry, camera, front_mask, samples, drop=-1):
    keep = np.asarray(geometry.face_object) != drop
    if front_mask is not None:
        keep &= front_mask
    return VISIBILITY["zbuffer"](geometry, camera, keep, samples)


def albedo(fragments, geometry, camera, materials, lights, specular="phong", *, stats=None):
    kd = np.asarray(materials.kd, np.float32)[np.asarray(geometry.face_material)]
    prim = fragments.prim
    rgb = np.where((prim >= 0)[..., None], kd[np.maximum(prim, 0)], 0).mean(axis=2)
    if stats is not None:
        stats["samples_lit"] = int(np.count_nonzero(prim >= 0))
    return rgb.astype(np.float32)


@pytest.fixture
def toys():
    v = VISIBILITY.register(Method("hide_object", "visibility", hide_object,
                                   "hide object: the depth buffer without one object",
                                   options=HideOptions))
    s = SHADING.register(Method("albedo", "shading", albedo, "albedo: kd, unlit"))
    yield v, s
    VISIBILITY.unregister("hide_object")
    SHADING.unregister("albedo")


def test_a_registered_visibility_method_renders_with_its_options(toys):
    """Object 1 (S1, the nearer square) hidden must give the scene without S1."""
    scene = renderlab.load_scene(SCENE, ["render.visibility=hide_object",
                                         "render.hide_object.drop=1"])
    assert scene.render.hide_object.drop == 1
    result = renderlab.render(scene)
    assert result.plan.visibility_run == "hide_object"
    assert result.stats["visibility"]["method"] == "zbuffer"

    data = renderlab.load_scene(SCENE).model_dump()
    data["objects"] = data["objects"][:1]
    truth = renderlab.render(scene_from_dict(data))
    assert np.array_equal(result.image, truth.image)
    assert np.array_equal(result.depth, truth.depth)
    # and it is not the unhidden scene: S1 covers part of the image
    assert not np.array_equal(result.image, renderlab.render(renderlab.load_scene(SCENE)).image)


def test_a_registered_method_options_are_validated_with_their_place(toys, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(SCENE.read_text() + "  \n")
    with pytest.raises(SceneError) as exc:
        renderlab.load_scene(path, ["render.visibility=hide_object",
                                    "render.hide_object.drop=many"])
    assert "render.hide_object.drop: expected an integer, found 'many'" in str(exc.value)
    with pytest.raises(SceneError) as exc:
        renderlab.load_scene(path, ["render.hide_objct.drop=1"])
    assert "did you mean 'hide_object'" in str(exc.value)


def test_a_registered_shading_method_shades_per_object(toys):
    """Albedo on one object, flat on the other, against flat under a unit ambient alone."""
    data = renderlab.load_scene(SCENE).model_dump()
    data["objects"][1]["shading"] = "albedo"
    data["lights"] = [{"type": "ambient", "intensity": [1, 1, 1]}]
    mixed = renderlab.render(scene_from_dict(data))
    assert set(mixed.plan.shading_methods) == {"albedo", "flat"}
    assert mixed.stats["shading"]["albedo"]["samples_lit"] > 0

    data["objects"][1]["shading"] = None
    flat = renderlab.render(scene_from_dict(data))
    np.testing.assert_allclose(mixed.image, flat.image, rtol=0, atol=1e-6)


def test_unknown_method_names_list_the_registry(toys):
    data = renderlab.load_scene(SCENE).model_dump()
    data["render"]["visibility"] = "hide_objekt"
    with pytest.raises(SceneError) as exc:
        scene_from_dict(data)
    msg = str(exc.value)
    assert "'hide_object'" in msg and "'zbuffer'" in msg and "did you mean 'hide_object'" in msg


def test_help_lists_every_registered_method(toys, capsys):
    from renderlab.cli import main

    with pytest.raises(SystemExit):
        main(["render", "--help"])
    out = capsys.readouterr().out
    for name in VISIBILITY.names() + SHADING.names(planned=True):
        assert name in out
    assert "hide object: the depth buffer without one object" in out


def test_the_pipeline_names_no_method():
    """Dispatch is generic: pipeline.py mentions no visibility or shading method by name."""
    source = (ROOT / "renderlab" / "pipeline.py").read_text()
    for name in VISIBILITY.names() + SHADING.names(planned=True):
        assert f'"{name}"' not in source and f"'{name}'" not in source, name
