"""Bad scenes: every problem is one ``file:line:col: path: message`` line, all reported at once,
and nothing but :class:`SceneError` ever escapes."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from renderlab.config import load_scene, scene_from_dict
from renderlab.config.schema import SHAPE_TYPES
from renderlab.errors import SceneError
from tests.helpers import examples_in_suite


def test_unknown_key_with_suggestion_and_position(write, minimal, problem):
    path = write(minimal + "render:\n  shadding: flat\n")
    assert problem(load_scene, path) == (
        f"{path}:8:3: render: unknown key 'shadding' (did you mean 'shading'?)")


def test_unknown_key_in_flow_mapping(write, minimal, problem, at):
    path = write(minimal.replace("material: red}", "material: red, shadding: flat}"))
    assert problem(load_scene, path) == (
        f"{at(path, 6, 'shadding')}: objects[0]: unknown key 'shadding' (did you mean 'shading'?)")


def test_unknown_top_level_key(write, minimal, problem):
    path = write("nmae: x\n" + minimal)
    assert problem(load_scene, path) == f"{path}:1:1: unknown key 'nmae' (did you mean 'name'?)"


def test_unknown_key_without_close_match(write, minimal, problem, at):
    path = write(minimal.replace("{kd: [0.8, 0.1, 0.1]}", "{kd: 0.5, zzzz: 1}"))
    assert problem(load_scene, path) == f"{at(path, 4, 'zzzz')}: materials.red: unknown key 'zzzz'"


def test_key_of_the_other_camera_type(write, minimal, problem, at):
    path = write(minimal.replace("target: [0, 0, 0]}", "target: [0, 0, 0], height: 4}"))
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 2, 'height')}: camera: unknown key 'height' "
                          f"for type 'perspective'")
    assert "'orthographic'" in msg


@pytest.mark.parametrize("snippet, shown, expected", [
    ("width: 64", "'abc'", "image.width: expected an integer, found 'abc'"),
    ("width: 64", "64.5", "image.width: expected a whole number, found 64.5"),
    ("width: 64", "[64]", "image.width: expected an integer, found [64]"),
])
def test_wrong_type(write, minimal, problem, snippet, shown, expected):
    path = write(minimal.replace(snippet, f"width: {shown}"))
    assert problem(load_scene, path) == f"{path}:1:9: {expected}"


def test_wrong_vector_length_and_element(write, minimal, problems, at):
    path = write(minimal.replace("origin: [0, 0, 5]", "origin: [0, 5]")
                 .replace("[0.8, 0.1, 0.1]", "[0.8, red, 0.1]"))
    assert problems(load_scene, path) == [
        f"{at(path, 2, 'origin')}: camera.origin: expected a list of 3 numbers, found [0, 5]",
        f"{at(path, 4, 'red,')}: materials.red.kd[1]: expected a number, found 'red'",
    ]


def test_long_values_are_truncated(write, minimal, problem):
    path = write(minimal.replace("width: 64", "width: [" + ", ".join(["123456"] * 50) + "]"))
    msg = problem(load_scene, path)
    assert msg.endswith("...") and len(msg.split("found ", 1)[1]) == 60


@pytest.mark.parametrize("value, shown", [(".nan", ".nan"), (".inf", ".inf"), ("-.Inf", "-.inf")])
def test_nan_and_inf_rejected(write, minimal, problem, at, value, shown):
    path = write(minimal.replace("[0.8, 0.1, 0.1]", f"[0.8, {value}, 0.1]"))
    assert problem(load_scene, path) == (
        f"{at(path, 4, value)}: materials.red.kd[1]: expected a finite number "
        f"(NaN and infinity are not allowed), found {shown}")


def test_nan_rejected_even_where_the_schema_takes_anything(write, minimal, problem, at):
    path = write(minimal + "sweep:\n  render.samples: [1, .nan]\n")
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 8, '.nan')}: sweep['render.samples'][1]: "
                          f"expected a finite number")


def test_nan_in_python_data(minimal, problem):
    import yaml
    data = yaml.safe_load(minimal)
    data["camera"]["fov"] = math.nan
    assert problem(scene_from_dict, data) == (
        "camera.fov: expected a finite number (NaN and infinity are not allowed), found .nan")


@pytest.mark.parametrize("width, expected", [
    ("0", "image.width: expected an integer > 0, found 0"),
    ("-640", "image.width: expected an integer > 0, found -640"),
    ("10240000", "image.width: expected at most 8192 pixels (the image.max_side cap), "
                 "found 10240000; set image.max_side to allow it"),
])
def test_bad_image_size(write, minimal, problem, width, expected):
    path = write(minimal.replace("width: 64", f"width: {width}"))
    assert problem(load_scene, path) == f"{path}:1:9: {expected}"


def test_both_sides_above_the_cap_and_max_side(write, minimal, problems):
    big = minimal.replace("{width: 64, height: 48}", "{width: 9000, height: 9001}")
    path = write(big)
    lines = problems(load_scene, path)
    assert [l.split(": ")[1] for l in lines] == ["image.width", "image.height"]
    assert lines[1].startswith(f"{path}:1:22: image.height: expected at most 8192 pixels")
    scene = load_scene(path, ["image.max_side=10000"])
    assert (scene.image.width, scene.image.height) == (9000, 9001)
    scene = load_scene(write(big.replace("height: 9001}", "height: 9001, max_side: 9001}")))
    assert scene.image.max_side == 9001


def test_unknown_material(write, minimal, problem, at):
    path = write(minimal.replace("material: red}", "material: rde}"))
    assert problem(load_scene, path) == (
        f"{at(path, 6, 'material')}: objects[0].material: unknown material 'rde' (did you mean 'red'?); "
        f"defined materials are: red")


def test_unknown_material_reported_alongside_other_errors(write, minimal, problems, at):
    path = write(minimal.replace("material: rde}", "").replace("material: red}", "material: rde}")
                 .replace("width: 64", "width: x"))
    lines = problems(load_scene, path)
    assert [l.split(": ")[1] for l in lines] == ["image.width", "objects[0].material"]
    assert lines[1].startswith(f"{at(path, 6, 'material')}: objects[0].material: "
                               f"unknown material 'rde'")


def test_repeated_object_names(write, minimal, problem, at):
    path = write(minimal.replace("material: red}", "material: red, name: a}")
                 + "  - {shape: {type: cube}, material: red, name: a}\n")
    assert problem(load_scene, path) == (
        f"{at(path, 7, 'name')}: objects[1].name: object name 'a' is already used by objects[0]; "
        f"names must be unique")


def test_duplicate_keys_name_both_lines(write, minimal, problems):
    path = write(minimal + "render:\n  shading: flat\n  samples: 4\n  shading: phong\n")
    assert problems(load_scene, path) == [
        f"{path}:10:3: render: duplicate key 'shading' (first defined at line 8; "
        f"a key may appear once)"]


def test_duplicate_top_level_section(write, minimal, problems):
    path = write(minimal + "materials: {red: {}}\n")
    lines = problems(load_scene, path)
    assert lines == [f"{path}:7:1: duplicate key 'materials' (first defined at line 3; "
                     f"a key may appear once)"]


@pytest.mark.parametrize("value,hint", [("bogus", ""), ("exakt", " (did you mean 'exact'?)")])
def test_bad_area_light_sampling_is_one_located_line(write, minimal, problem, at, value, hint):
    path = write(minimal + "lights:\n  - {type: area, center: [0, 2, 0], u: [1, 0, 0], "
                 f"v: [0, 0, 1], radiance: 1, sampling: {value}}}\n")
    assert problem(load_scene, path) == (
        f"{at(path, 8, 'sampling')}: lights[0].sampling: expected one of 'exact' or 'grid', "
        f"found '{value}'{hint}")


def test_bad_shape_type_lists_allowed_types(write, minimal, problem, at):
    path = write(minimal.replace("type: sphere", "type: sphre"))
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 6, 'type')}: objects[0].shape.type: expected one of sphere, uv_sphere")
    assert all(t in msg for t in SHAPE_TYPES)
    assert msg.endswith("found 'sphre' (did you mean 'sphere'?)")


def test_missing_shape_type(write, minimal, problem, at):
    path = write(minimal.replace("{type: sphere}", "{subdivisions: 2}"))
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 6, 'shape')}: objects[0].shape: missing key 'type'; expected one of")


def test_shape_field_error_drops_the_union_tag(write, minimal, problem, at):
    path = write(minimal.replace("{type: sphere}", "{type: sphere, subdivisions: 99}"))
    assert problem(load_scene, path) == (
        f"{at(path, 6, 'subdivisions')}: objects[0].shape.subdivisions: expected an integer <= 9, found 99")


def test_rotation_typo_reports_the_mapping_form_only(write, minimal, problems, at):
    path = write(minimal.replace("material: red}",
                                 "material: red, transform: {rotate: {axsi: [0, 1, 0], angle: 9}}}"))
    assert problems(load_scene, path) == [
        f"{at(path, 6, 'rotate')}: objects[0].transform.rotate: missing required key 'axis'",
        f"{at(path, 6, 'axsi')}: objects[0].transform.rotate: unknown key 'axsi' (did you mean 'axis'?)",
    ]


def test_camera_up_parallel_to_view(write, minimal, problem, at):
    path = write(minimal.replace("target: [0, 0, 0]}", "target: [0, 0, 0], up: [0, 0, -3]}"))
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 2, 'up:')}: camera.up: camera up [0.0, 0.0, -3.0] is parallel "
                          f"to the view direction")


def test_camera_target_equals_origin_and_far_before_near(write, minimal, problems, at):
    path = write(minimal.replace("target: [0, 0, 0]}", "target: [0, 0, 5], near: 2, far: 1}"))
    lines = problems(load_scene, path)
    assert [l.split(": ")[1] for l in lines] == ["camera.target", "camera.far"]
    assert lines[0].startswith(f"{at(path, 2, 'target')}: camera.target: camera target equals its origin")


def test_polygon_face_index_points_at_the_face(write, minimal, problem, at):
    path = write(minimal + (
        "  - shape:\n"
        "      type: polygons\n"
        "      vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n"
        "      faces: [[0, 1, 2], [0, 1, 7]]\n"
        "    material: red\n"))
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 10, '[0, 1, 7]')}: objects[1].shape.faces[1]: refers to vertex 7")


def test_missing_required_sections(write, problems):
    path = write("image: {width: 8, height: 8}\n")
    assert problems(load_scene, path) == [
        f"{path}:1:1: missing required key 'camera'",
        f"{path}:1:1: missing required key 'materials'",
        f"{path}:1:1: missing required key 'objects'",
    ]


def test_missing_mesh_file(write, minimal, problem, at):
    path = write(minimal.replace("{type: sphere}", "{type: mesh, path: nope/bunny.obj}"))
    assert problem(load_scene, path) == (
        f"{at(path, 6, 'path')}: objects[0].shape.path: mesh file not found: "
        f"{path.parent.absolute() / 'nope/bunny.obj'}")


def test_many_errors_reported_together_in_file_order(write, minimal, problems):
    path = write(minimal.replace("width: 64", "width: 0").replace("type: sphere", "type: ball")
                 + "render: {shading: gourad, samples: 3}\nlights:\n  - {type: point}\n")
    lines = problems(load_scene, path)
    assert [l.split(":")[1] for l in lines] == ["1", "6", "7", "7", "9", "9"]
    assert "image.width" in lines[0] and "objects[0].shape.type" in lines[1]
    assert "did you mean 'gouraud'" in lines[2] and "samples must be one of" in lines[3]
    assert lines[4].endswith("lights[0]: missing required key 'position'")
    assert lines[5].endswith("lights[0]: missing required key 'intensity'")


def test_errors_inside_an_alias_point_at_the_anchor(write, problems, at):
    path = write("""\
        image: {width: 8, height: 8}
        camera: {type: perspective, origin: [0, 0, 5], target: [0, 0, 0]}
        materials: {red: {}}
        objects:
          - &ball {shape: {type: sphere}, material: red, smooth: maybe}
          - *ball
        """)
    where = at(path, 5, "smooth")
    assert problems(load_scene, path) == [
        f"{where}: objects[0].smooth: expected true or false, found 'maybe'",
        f"{where}: objects[1].smooth: expected true or false, found 'maybe'",
    ]


def test_python_data_errors_have_no_line_numbers(minimal, problem, problems):
    import yaml
    data = yaml.safe_load(minimal)
    data["image"]["widht"] = 3
    assert problem(scene_from_dict, data) == "image: unknown key 'widht' (did you mean 'width'?)"
    assert problem(scene_from_dict, data, source="s.yaml").startswith("s.yaml: image: unknown")
    assert problem(scene_from_dict, [1, 2]) == "expected a mapping at the top level, found [1, 2]"


# --------------------------------------------------------------------------- YAML level
@pytest.mark.parametrize("text, where, start", [
    ("image: [1, 2\n", "2:1", "YAML syntax error: expected ',' or ']'"),
    ("image:\n  width: 1\n width: 2\n", "3:2", "YAML syntax error: "),
    ("a: 1\n---\nb: 2\n", "2:1", "YAML syntax error: expected a single document"),
    ("image: *nowhere\n", "1:8", "YAML syntax error: found undefined alias"),
    ("image:\n\twidth: 1\n", "2:1", "YAML syntax error: found character '\\t'"),
])
def test_yaml_syntax_errors(write, problem, text, where, start):
    path = write(text)
    assert problem(load_scene, path).startswith(f"{path}:{where}: {start}")


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "---\n"])
def test_empty_file(write, problem, text):
    path = write(text)
    assert problem(load_scene, path) == (
        f"{path}:1:1: the scene file is empty; expected a mapping with image, camera, "
        f"materials and objects")


@pytest.mark.parametrize("text, found", [("- a\n- b\n", "['a', 'b']"), ("hello\n", "'hello'"),
                                         ("42\n", "42")])
def test_top_level_not_a_mapping(write, problem, text, found):
    path = write(text)
    assert problem(load_scene, path) == (
        f"{path}:1:1: expected a mapping at the top level (image:, camera:, materials:, "
        f"objects:, ...), found {found}")


def test_unsafe_tags_are_refused(write, minimal, tmp_path, problem, at):
    flag = tmp_path / "pwned"
    path = write(minimal.replace("{width: 64, height: 48}",
                                 f"!!python/object/apply:os.system ['touch {flag}']"))
    msg = problem(load_scene, path)
    assert msg.startswith(f"{at(path, 1, '!!')}: image: unsupported tag")
    assert not flag.exists()
    path = write(minimal.replace("width: 64", "width: !!python/name:os.system ''"))
    assert "cannot read this value" in problem(load_scene, path)


def test_recursive_alias(write, problems, at):
    path = write("image: &a {width: *a, height: 4}\n")
    lines = problems(load_scene, path)
    assert f"{at(path, 1, 'width')}: image.width: recursive alias: an anchor refers to itself" in lines
    assert sum("image.width" in line for line in lines) == 1      # no knock-on error


def test_unreadable_files(tmp_path, problem):
    assert problem(load_scene, tmp_path / "none.yaml") == (
        f"{tmp_path / 'none.yaml'}: cannot read the scene file: No such file or directory")
    assert "cannot read the scene file" in problem(load_scene, tmp_path)
    binary = tmp_path / "b.yaml"
    binary.write_bytes(b"image: \xff\xfe\x00")
    assert problem(load_scene, binary).startswith(f"{binary}: not a UTF-8 text file")


# --------------------------------------------------------------------------- never a traceback
_KEYS = st.sampled_from(["image", "camera", "materials", "objects", "lights", "render", "type",
                         "width", "height", "origin", "target", "up", "shape", "material",
                         "kd", "name", "transform", "rotate", "scale", "sweep", "faces",
                         "vertices", "sphere", "point", "mesh", "path", "samples", 0, 1, None])
_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10, 10**6), st.floats(),
                     st.text(max_size=8), st.sampled_from(["sphere", "perspective", "red"]))
_DATA = st.recursive(_SCALARS, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.dictionaries(_KEYS, kids, max_size=5)), max_leaves=30)


@settings(max_examples=examples_in_suite(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.dictionaries(_KEYS, _DATA, max_size=6))
def test_random_data_gives_scene_error_only(data):
    try:
        scene_from_dict(data)
    except SceneError as exc:
        assert exc.problems and all(isinstance(p, str) and "\n" not in p for p in exc.problems)


@settings(max_examples=examples_in_suite(200), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(text=st.text(alphabet=st.sampled_from(list("ab:- {}[],&*!|>'\"#\n\t.0123xyz<")),
                    max_size=60))
def test_random_text_gives_scene_error_only(tmp_path, text):
    path = tmp_path / "fuzz.yaml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert all(p.startswith(str(path)) and "\n" not in p for p in info.value.problems)
