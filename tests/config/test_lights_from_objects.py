"""``lights[i].from_object``: an area light whose rectangle and radiance are an emissive
parallelogram object's, resolved when the scene is validated; and its one-line errors."""

import math

import numpy as np
import pytest

from renderlab.cli import main
from renderlab.config import load_scene, scene_from_dict
from renderlab.config.schema import AreaLight
from renderlab.errors import SceneError
from renderlab.scene.build import build_geometry
from renderlab.scene.lights import area_corners

LAMP_Y = 2.0
#: Counter-clockwise seen from below: the lamp faces -y.
LAMP = {"name": "lamp", "shape": {"type": "polygons",
                                  "vertices": [[-0.5, LAMP_Y, -0.25], [0.5, LAMP_Y, -0.25],
                                               [0.5, LAMP_Y, 0.25], [-0.5, LAMP_Y, 0.25]],
                                  "faces": [[0, 1, 2, 3]]},
        "material": "glow"}
FLOOR = {"name": "floor", "shape": {"type": "plane", "size": [6, 6]}, "material": "m"}
MATERIALS = {"m": {"kd": 0.6}, "glow": {"kd": 0.0, "emission": [3.0, 2.5, 2.0]}}


def _data(lights, objects=None, materials=None):
    return {"image": {"width": 8, "height": 6},
            "camera": {"origin": [0, 1, 4], "target": [0, 0, 0]},
            "materials": materials or MATERIALS, "objects": objects or [FLOOR, LAMP],
            "lights": lights}


def _problems(data) -> list[str]:
    with pytest.raises(SceneError) as exc:
        scene_from_dict(data)
    return exc.value.problems


def test_the_light_is_the_objects_face_and_emission():
    scene = scene_from_dict(_data([{"type": "area", "from_object": "lamp", "samples": 4}]))
    light = scene.lights[0]
    assert light.center == (0.0, LAMP_Y, 0.0)
    assert light.u == (1.0, 0.0, 0.0) and light.v == (0.0, 0.0, 0.5)
    assert light.radiance == (3.0 / math.pi, 2.5 / math.pi, 2.0 / math.pi)
    assert np.cross(light.u, light.v)[1] < 0            # shines down, as the face is wound
    assert light.samples == 4 and light.sampling == "exact"


@pytest.mark.parametrize("transform", [
    {"rotate": [{"axis": [1, 2, 0.5], "angle": 37}], "translate": [0.3, -1, 2],
     "scale": [1.5, 0.7, 2.0]},
    {"scale": [-1, 1, 1], "rotate": {"axis": [0, 0, 1], "angle": 20}},   # a mirror
    {"scale": [1, -2, -3]},
])
@pytest.mark.parametrize("shape", ["polygons", "plane"])
def test_after_any_transform_the_light_is_the_built_face(transform, shape):
    """The rectangle's corners are the built lamp's vertices, and u x v is the built
    face's normal (a mirror reverses the winding in the build, and the light with it)."""
    lamp = dict(LAMP, transform=transform)
    if shape == "plane":
        lamp["shape"] = {"type": "plane", "size": [1.0, 0.5]}
    scene = scene_from_dict(_data([{"type": "area", "from_object": "lamp"}], [FLOOR, lamp]))
    g = build_geometry(scene)
    faces = g.object_faces(1)
    built = g.vertices[np.unique(g.faces[faces])]
    light = scene.lights[0]
    corners = area_corners(light.center, light.u, light.v)
    for c in corners:
        assert np.min(np.linalg.norm(built - c, axis=1)) < 1e-12 * (1 + np.abs(c).max())
    n = np.cross(light.u, light.v)
    for f in faces:
        assert np.dot(g.face_normals[f], n / np.linalg.norm(n)) > 1 - 1e-12


def test_the_dump_keeps_from_object_and_loads_back_to_the_same_light():
    scene = scene_from_dict(_data([{"type": "area", "from_object": "lamp"}]))
    dumped = scene.model_dump(mode="json")
    assert dumped["lights"][0]["from_object"] == "lamp"
    assert "center" not in dumped["lights"][0]
    assert scene_from_dict(dumped).lights == scene.lights


def test_print_scene_keeps_from_object_and_reproduces_the_light(tmp_path, capsys):
    import yaml

    path = tmp_path / "lamp.yaml"
    path.write_text(yaml.safe_dump(_data([{"type": "area", "from_object": "lamp"}])))
    assert main(["render", "--print-scene", str(path),
                 "objects.1.transform.translate=[0.5,0,0]"]) == 0
    saved = tmp_path / "printed.yaml"
    saved.write_text(capsys.readouterr().out)
    printed = load_scene(saved)
    assert printed.lights[0].from_object == "lamp"
    assert printed.lights == load_scene(path, ["objects.1.transform.translate=[0.5,0,0]"]).lights
    assert printed.lights[0].center == (0.5, LAMP_Y, 0.0)


def test_one_object_may_be_two_lights():
    scene = scene_from_dict(_data([{"type": "area", "from_object": "lamp"},
                                   {"type": "area", "from_object": "lamp", "samples": 1,
                                    "sampling": "grid"}]))
    assert scene.lights[0].center == scene.lights[1].center


# --------------------------------------------------------------------------- errors
def test_unknown_object_lists_the_names():
    assert _problems(_data([{"type": "area", "from_object": "lmap"}])) == [
        "lights[0].from_object: unknown object 'lmap' (did you mean 'lamp'?); named objects "
        "are: floor, lamp"]


def test_unknown_object_is_reported_beside_other_problems():
    data = _data([{"type": "area", "from_object": "nothing"}])
    data["image"] = {"width": 0, "height": 6}
    bad = _problems(data)
    assert "lights[0].from_object: unknown object 'nothing'; named objects are: floor, " \
           "lamp" in bad
    assert any(p.startswith("image.width:") for p in bad)


@pytest.mark.parametrize("shape,why", [
    ({"type": "cube"}, "its shape is a cube"),
    ({"type": "polygons", "vertices": [[0, 2, 0], [1, 2, 0], [1, 2, 1], [0, 2, 1]],
      "faces": [[0, 1, 2], [0, 2, 3]]}, "has 2 face(s) of 3, 3 vertices"),
    ({"type": "polygons", "vertices": [[0, 2, 0], [1, 2, 0], [1.5, 2, 1], [0, 2, 1]],
      "faces": [[0, 1, 2, 3]]}, "is not a parallelogram"),
    ({"type": "polygons", "vertices": [[0, 2, 0], [1, 2, 0], [1, 2.2, 1], [0, 2, 1]],
      "faces": [[0, 1, 2, 3]]}, "is not planar"),
    ({"type": "polygons", "vertices": [[0, 2, 0], [1, 2, 0], [2, 2, 0], [3, 2, 0]],
      "faces": [[0, 1, 2, 3]]}, "has no area"),
])
def test_an_object_that_is_not_one_parallelogram(shape, why):
    bad = _problems(_data([{"type": "area", "from_object": "lamp"}],
                          [FLOOR, dict(LAMP, shape=shape)]))
    assert len(bad) == 1
    assert bad[0].startswith("lights[0].from_object: object 'lamp' is not one planar "
                             "parallelogram: ") and why in bad[0]


def test_a_material_without_emission():
    assert _problems(_data([{"type": "area", "from_object": "floor"}])) == [
        "lights[0].from_object: object 'floor''s material 'm' has no emission, so the light "
        "would have no radiance; set materials.m.emission"]


@pytest.mark.parametrize("extra", [{"center": [0, 1, 0]}, {"radiance": 2, "u": [1, 0, 0]}])
def test_from_object_and_a_rectangle_key(extra):
    bad = _problems(_data([{"type": "area", "from_object": "lamp", **extra}]))
    assert len(bad) == 1
    first = next(iter(extra)) if "center" in extra else "u"
    assert bad[0].startswith(f"lights[0].{first}: from_object 'lamp' gives the light its "
                             f"rectangle and radiance; remove ")
    assert bad[0].endswith(" or from_object")


def test_neither_from_object_nor_a_rectangle_is_the_missing_key_error():
    assert _problems(_data([{"type": "area", "u": [1, 0, 0], "v": [0, 0, 1],
                             "radiance": 1}])) == ["lights[0]: missing required key 'center'"]
    assert _problems(_data([{"type": "area"}])) == [
        f"lights[0]: missing required key '{k}'" for k in ("center", "u", "v", "radiance")]


def test_a_hand_written_light_is_unchanged():
    light = AreaLight(type="area", center=(0, 1, 0), u=(1, 0, 0), v=(0, 0, 1), radiance=2)
    assert light.from_object is None and light.radiance == (2.0, 2.0, 2.0)
    with pytest.raises(ValueError, match="zero area"):
        AreaLight(type="area", center=(0, 1, 0), u=(1, 0, 0), v=(2, 0, 0), radiance=2)
