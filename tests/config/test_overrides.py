"""Command-line overrides: ``dotted.key=value`` applied to the raw data before validation."""

import pytest
import yaml

from renderlab.config import apply_overrides, load_scene, scene_from_dict
from renderlab.errors import SceneError

LIGHTS = """\
lights:
  - {type: ambient, intensity: 0.1}
  - {type: point, position: [0, 4, 0], intensity: 5}
"""


@pytest.fixture
def scene_file(write, minimal):
    return write(minimal + LIGHTS)


def test_overrides_are_applied_and_typed(scene_file):
    scene = load_scene(scene_file, ["render.shading=gouraud", "image.width=320",
                                    "lights[1].intensity=[1, 2, 3]", "camera.fov=55.5"])
    assert scene.render.shading == "gouraud"
    assert scene.image.width == 320 and isinstance(scene.image.width, int)
    assert scene.lights[1].intensity == (1.0, 2.0, 3.0)
    assert scene.camera.fov == 55.5


@pytest.mark.parametrize("override", ["objects[0].material=blue", "objects.0.material=blue",
                                      "objects[-1].material=blue"])
def test_list_index_forms(write, minimal, override):
    path = write(minimal.replace("materials:", "materials:\n  blue: {kd: 0.2}"))
    assert load_scene(path, [override]).objects[0].material == "blue"


def test_override_creates_missing_sections(scene_file):
    scene = load_scene(scene_file, ["render.depth_cue.near=2", "render.depth_cue.far=12",
                                    "expect.max_rmse=0.01", "materials.new.kd=0.3"])
    assert (scene.render.depth_cue.near, scene.render.depth_cue.far) == (2, 12)
    assert scene.expect.max_rmse == 0.01 and scene.materials["new"].kd == (0.3, 0.3, 0.3)


def test_whole_subtree_as_flow_mapping(scene_file):
    scene = load_scene(scene_file, ["objects[0].shape={type: torus, major: 2}"])
    assert scene.objects[0].shape.type == "torus" and scene.objects[0].shape.major == 2


def test_later_override_wins_and_name(scene_file):
    scene = load_scene(scene_file, ["image.width=10", "image.width=20", "name=renamed"])
    assert scene.image.width == 20 and scene.name == "renamed"


def test_bad_path_names_the_override(scene_file, problem):
    assert problem(load_scene, scene_file, ["render.shadng=flat"]) == (
        f"{scene_file}: override 'render.shadng=flat': unknown key 'shadng' "
        f"(did you mean 'shading'?)")


@pytest.mark.parametrize("override, message", [
    ("rendr.shading=flat", "unknown key 'rendr' (did you mean 'render'?)"),
    ("camera.height=3", "unknown key 'height'"),                 # perspective has no height
    ("lights[0].position=[1, 2, 3]", "unknown key 'position'"),  # ambient has no position
    ("objects[3].material=red", "index 3 is out of range: objects has 1 item"),
    ("objects.x.material=red", "expected a list index such as [0], found key 'x'"),
    ("image.width.x=3", "image.width is 64, not a mapping or a list"),
    ("render..shading=flat", "expected a dotted path"),
    ("render.shading", "expected dotted.key=value"),
    ("image.width=[1, 2", "YAML syntax error"),
    ("image.width={a: 1, a: 2}", "duplicate key 'a'"),
])
def test_bad_overrides(scene_file, problem, override, message):
    msg = problem(load_scene, scene_file, [override])
    assert msg.startswith(f"{scene_file}: override {override!r}: "), msg
    assert message in msg


def test_type_errors_say_they_came_from_the_override(scene_file, problems):
    lines = problems(load_scene, scene_file, ["image.width=abc", "render.shading=gourad",
                                              "lights[1].intensity=[1, 1]"])
    assert lines == [
        f"{scene_file}: override 'image.width=abc': image.width: expected an integer, found 'abc'",
        f"{scene_file}: override 'lights[1].intensity=[1, 1]': lights[1].intensity: "
        f"expected a list of 3 numbers, found [1, 1]",
        f"{scene_file}: override 'render.shading=gourad': render.shading: expected one of "
        f"'flat', 'gouraud', 'phong' or 'fast_phong', found 'gourad' (did you mean 'gouraud'?)",
    ]


def test_missing_key_inside_created_section_blames_the_override(scene_file, problem):
    assert problem(load_scene, scene_file, ["render.depth_cue.near=2"]) == (
        f"{scene_file}: override 'render.depth_cue.near=2': render.depth_cue: "
        f"missing required key 'far'")


def test_file_and_override_problems_together(write, minimal, problems):
    path = write(minimal.replace("height: 48", "height: 0"))
    lines = problems(load_scene, path, ["image.width=0", "render.shadng=x"])
    assert lines == [
        f"{path}:1:20: image.height: expected an integer > 0, found 0",
        f"{path}: override 'render.shadng=x': unknown key 'shadng' (did you mean 'shading'?)",
        f"{path}: override 'image.width=0': image.width: expected an integer > 0, found 0",
    ]


def test_max_side_override_unlocks_a_big_image(write, minimal, problem):
    path = write(minimal)
    assert "set image.max_side" in problem(load_scene, path, ["image.width=10000"])
    assert load_scene(path, ["image.width=10000", "image.max_side=10000"]).image.width == 10000


def test_nan_override_rejected(scene_file, problem):
    assert problem(load_scene, scene_file, ["camera.fov=.nan"]) == (
        f"{scene_file}: override 'camera.fov=.nan': camera.fov: expected a finite number "
        f"(NaN and infinity are not allowed), found .nan")


def test_override_on_an_alias_changes_only_that_path(write):
    path = write("""\
        image: {width: 8, height: 8}
        camera: {type: perspective, origin: [0, 0, 5], target: [0, 0, 0]}
        materials: {red: {}, blue: {}}
        objects:
          - &ball {shape: {type: sphere}, material: red}
          - *ball
        """)
    scene = load_scene(path, ["objects[1].material=blue"])
    assert [o.material for o in scene.objects] == ["red", "blue"]


def test_sweep_keys_are_checked_as_override_paths(write, minimal, problem, at):
    path = write(minimal + "sweep:\n  render.shadng: [flat, phong]\n")
    assert problem(load_scene, path) == (
        f"{at(path, 8, 'render.shadng')}: sweep['render.shadng']: unknown key 'shadng' "
        f"(did you mean 'shading'?)")


def test_apply_overrides_on_raw_data(minimal):
    data = yaml.safe_load(minimal)
    new = apply_overrides(data, ["render.shading=flat", ("image.width", 99),
                                 ("objects.0.shape", {"type": "cube"})])
    assert new["render"] == {"shading": "flat"} and new["image"]["width"] == 99
    assert new["objects"][0]["shape"] == {"type": "cube"}
    assert "render" not in data and data["image"]["width"] == 64      # input untouched
    assert data["objects"][0]["shape"] == {"type": "sphere"}
    assert new["materials"] is data["materials"]                      # untouched parts shared
    assert scene_from_dict(new).objects[0].shape.type == "cube"


def test_apply_overrides_reports_every_bad_one(minimal):
    with pytest.raises(SceneError) as info:
        apply_overrides(yaml.safe_load(minimal), ["render.x=1", "image.width=3", "imag.w=2"])
    assert info.value.problems == [
        "override 'render.x=1': unknown key 'x'",
        "override 'imag.w=2': unknown key 'imag' (did you mean 'image'?)",
    ]


def test_switching_the_camera_type(scene_file, problem):
    scene = load_scene(scene_file, ["camera.type=orthographic", "camera.height=3"])
    assert scene.camera.type == "orthographic" and scene.camera.height == 3
    msg = problem(load_scene, scene_file, ["camera.type=orthographic"])
    assert msg == (f"{scene_file}: override 'camera.type=orthographic': camera: "
                   f"missing required key 'height'")
