"""Hostile and unlucky scene files: nothing crashes, nothing escapes, nothing is lost.

Each case runs the command line as a user would (``renderlab validate F`` and ``renderlab
render F --out DIR``) and checks the same four things: the exit code, that the error is
one line naming the place (``file:line:col: field.path: message``), that there is no
traceback, and that no file is left behind.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from renderlab.cli import main
from renderlab.config import load_scene
from renderlab.config._yaml import MAX_ALIAS_VALUES, MAX_NESTING
from renderlab.errors import RenderlabError, SceneError
from renderlab.tolerances import TOL

BASE = """\
image: {width: 16, height: 12}
camera: {type: perspective, origin: [0, 0, 5], target: [0, 0, 0]}
materials:
  red: {kd: [0.8, 0.1, 0.1]}
objects:
  - {shape: {type: sphere, subdivisions: 1}, material: red}
lights:
  - {type: point, position: [3, 4, 5], intensity: 20}
"""


def run(capsys, *argv) -> tuple[int, list[str]]:
    """``main(argv)``: (exit code, stderr lines); stdout is dropped."""
    code = main(list(argv))
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err.splitlines()


def one_error(tmp_path, capsys, text: str, line: int, token, field: str,
              message: str) -> str:
    """Write `text` as a scene; check that validate and render both fail with the one line
    ``scene.yaml:line:col: field: message...`` (col where `token` starts on that line, or
    `token` itself when it is a number), print nothing else, and leave no output behind.
    Returns the line."""
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    before = sorted(tmp_path.rglob("*"))
    col = token if isinstance(token, int) else text.splitlines()[line - 1].index(token) + 1
    head = f"{path}:{line}:{col}: {field}: "
    code, lines = run(capsys, "validate", str(path))
    assert code == 1
    assert len(lines) == 1, lines
    assert re.match(r"\S+:\d+:\d+: \S+: .+", lines[0])
    assert lines[0].startswith(head + message), (lines[0], head + message)
    out = tmp_path / "out"
    code, lines = run(capsys, "render", str(path), "--out", str(out))
    assert code == 1
    assert lines == [f"renderlab: error: {head}{lines[0].split(head, 1)[1]}"], lines
    assert not out.exists()
    assert sorted(tmp_path.rglob("*")) == before
    return lines[0]


# --------------------------------------------------------------------------- aliases
def _laughs(levels: int) -> str:
    """The "billion laughs": `levels` anchors of nine aliases of the previous one each."""
    items = ["&a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"] + [
        f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels + 1)]
    return BASE + "sweep:\n  render.samples:\n" + "".join(f"    - {it}\n" for it in items)


@pytest.mark.parametrize("levels", [8, 9])
def test_billion_laughs_is_refused_in_milliseconds(tmp_path, capsys, levels):
    text = _laughs(levels)
    assert len(text.encode()) < 1000
    t0 = time.perf_counter()
    # at the anchor whose repetition passes the limit, as errors inside aliases are
    one_error(tmp_path, capsys, text, 15, "&a4", "sweep['render.samples'][5][0]",
              f"aliases expand the document too far: repeating the anchored values would "
              f"make more than {MAX_ALIAS_VALUES} values")
    assert time.perf_counter() - t0 < 5          # refused before expanding, not minutes later


def test_modest_aliases_still_work(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(_laughs(3))                   # 9**4 values: reuse, not an attack
    scene = load_scene(path)
    assert len(scene.sweep["render.samples"]) == 4


def test_aliases_nested_in_aliases_are_bounded_in_depth(tmp_path, capsys):
    chain = "".join(f"    - &c{i} [*c{i - 1}]\n" for i in range(1, 200))
    text = BASE + "sweep:\n  render.samples:\n    - &c0 [1]\n" + chain
    # c_i nests i + 1 levels deep; under sweep['render.samples'][i] that passes the limit at i = 60
    one_error(tmp_path, capsys, text, 10 + MAX_NESTING - 4, "&c",
              f"sweep['render.samples'][{MAX_NESTING - 4}][0]", "nested too deeply")


# --------------------------------------------------------------------------- nesting
@pytest.mark.parametrize("depth", [100, 999, 1000, 5000])
def test_deep_nesting_is_one_line(tmp_path, capsys, depth):
    text = BASE + "sweep:\n  render.samples: " + "[" * depth + "]" * depth + "\n"
    # the list at path length MAX_NESTING: the (MAX_NESTING - 1)th '[' (the first is at length 2)
    col = len("  render.samples: ") + MAX_NESTING - 1
    line = one_error(tmp_path, capsys, text, 10, col, "sweep['render.samples'][0][0]",
                     "nested too deeply: more than 64 levels")
    assert len(line) < 300


def test_deep_mapping_nesting_is_one_line(tmp_path, capsys):
    text = BASE + "render: " + "{a: " * 1200 + "1" + "}" * 1200 + "\n"
    one_error(tmp_path, capsys, text, 9, len("render: ") + 1 + 4 * (MAX_NESTING - 1),
              "render.a.a.a", "nested too deeply")


def test_deep_python_data_is_one_line():
    from renderlab.config import scene_from_dict

    deep: list = []
    for _ in range(3000):
        deep = [deep]
    with pytest.raises(SceneError) as info:
        scene_from_dict({"image": {"width": 4, "height": 4}, "sweep": {"render.samples": deep}})
    assert any("nested too deeply" in p for p in info.value.problems)


# --------------------------------------------------------------------------- magnitudes
@pytest.mark.parametrize("old, new, line, token, field", [
    ("intensity: 20", "intensity: 1e308", 8, "intensity", "lights[0].intensity"),
    ("intensity: 20", "intensity: [1, 1e16, 1]", 8, "1e16", "lights[0].intensity[1]"),
    ("origin: [0, 0, 5]", "origin: [0, 0, 1e308]", 2, "1e308", "camera.origin[2]"),
    ("position: [3, 4, 5]", "position: [-2e15, 4, 5]", 8, "-2e15", "lights[0].position[0]"),
    ("kd: [0.8, 0.1, 0.1]", "kd: 1e300", 4, "kd", "materials.red.kd"),
    ("material: red}", "material: red, transform: {scale: 1e200}}", 6, "scale",
     "objects[0].transform.scale"),
    ("width: 16", "width: 100000000000000000000", 1, "width", "image.width"),
])
def test_overflowing_numbers_are_refused_where_they_are(tmp_path, capsys, old, new, line,
                                                        token, field):
    one_error(tmp_path, capsys, BASE.replace(old, new), line, token, field,
              "expected a number between -1e15 and 1e15 (larger magnitudes overflow")


def test_the_limit_itself_is_accepted(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(BASE.replace("intensity: 20", f"intensity: {TOL.max_magnitude:g}"))
    assert load_scene(path).lights[0].intensity == (TOL.max_magnitude,) * 3


def test_overflow_in_an_override_names_the_override(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text(BASE)
    code, lines = run(capsys, "render", str(path), "camera.origin=[0, 0, 1e300]",
                      "--out", str(tmp_path / "out"))
    assert code == 1 and len(lines) == 1
    assert lines[0].startswith(f"renderlab: error: {path}: override 'camera.origin=[0, 0, "
                               f"1e300]': camera.origin[2]: expected a number between")
    assert not (tmp_path / "out").exists()


def test_too_bright_lights_never_write_inf_pixels(tmp_path, capsys):
    # every number is within the limit, but their product is not: the pipeline's last
    # check refuses the image before any file is written
    text = (BASE.replace("kd: [0.8, 0.1, 0.1]", "kd: 1e15")
            .replace("intensity: 20", "intensity: 1e15, attenuation: [1e-300, 0, 0]"))
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    code, lines = run(capsys, "render", str(path), "--out", str(out))
    assert code == 1 and len(lines) == 1
    assert lines[0].startswith(f"renderlab: error: {path}: render: ")
    assert "non-finite" in lines[0] and "Likely cause" in lines[0]
    assert not out.exists()


def test_largest_accepted_values_render_finite(tmp_path):
    import renderlab

    text = (BASE.replace("origin: [0, 0, 5]", "origin: [0, 0, 5e14]")
            .replace("target: [0, 0, 0]}", "target: [0, 0, 0], near: 1e6, far: 1e15}")
            .replace("material: red}", "material: red, transform: {scale: 1e14}}")
            .replace("intensity: 20", "intensity: 1e15"))
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    result = renderlab.render(load_scene(path))
    assert np.isfinite(result.image).all() and (result.object_id >= 0).any()
    assert np.isfinite(result.depth[result.object_id >= 0]).all()


# --------------------------------------------------------------------------- precision
def test_near_far_ratio_beyond_depth_precision_is_refused(tmp_path, capsys):
    text = BASE.replace("target: [0, 0, 0]}", "target: [0, 0, 0], near: 1e-14}")
    line = one_error(tmp_path, capsys, text, 2, "near", "camera.near",
                     "far / near = 1e+16 is more than 1e9")
    assert "raise near to at least 1e-07" in line


def test_near_far_ratio_at_the_bound_is_accepted_and_orthographic_is_exempt(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(BASE.replace("target: [0, 0, 0]}", "target: [0, 0, 0], near: 1e-7}"))
    load_scene(path)
    path.write_text(BASE.replace("type: perspective,", "type: orthographic, height: 3,")
                    .replace("target: [0, 0, 0]}", "target: [0, 0, 0], near: 1e-14}"))
    load_scene(path)


def test_tiny_scale_names_the_real_limit(tmp_path, capsys):
    text = BASE.replace("material: red}", "material: red, transform: {scale: 1e-13}}")
    one_error(tmp_path, capsys, text, 6, "scale", "objects[0].transform.scale",
              "scale components must be at least 1e-12 in magnitude")
    zero = BASE.replace("material: red}", "material: red, transform: {scale: [1, 0, 1]}}")
    one_error(tmp_path, capsys, zero, 6, "scale", "objects[0].transform.scale",
              "scale components must be non-zero (a zero scale flattens the object)")


# --------------------------------------------------------------------------- one line each
@pytest.mark.parametrize("old, new, line, token, field", [
    ("intensity: 20", "intensity: -1", 8, "intensity", "lights[0].intensity"),
    ("kd: [0.8, 0.1, 0.1]", "kd: -0.5", 4, "kd", "materials.red.kd"),
])
def test_one_scalar_mistake_is_one_line(tmp_path, capsys, old, new, line, token, field):
    one_error(tmp_path, capsys, BASE.replace(old, new), line, token, field,
              "expected a number >= 0.0, found -")


def test_argument_without_equals_gets_the_override_hint(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text(BASE)
    out = tmp_path / "out"
    code, lines = run(capsys, "render", str(path), "image.width", "--out", str(out))
    assert code == 1
    assert lines == ["renderlab: error: image.width: no such scene file; overrides are "
                     "key=value (did you mean image.width=VALUE?)"]
    assert not out.exists()          # nothing rendered: not even the good scene
    code, lines = run(capsys, "render", str(tmp_path / "nope.yaml"), "--out", str(out))
    assert code == 1 and lines == [f"renderlab: error: {tmp_path / 'nope.yaml'}: no such "
                                   f"scene file; overrides are key=value"]


def test_unlocated_errors_keep_their_shape():
    # RenderlabError lines from stages after the loader (no YAML position) stay one line
    from renderlab.scene.camera import camera_from_config

    class Cam:
        type, origin, target, up, fov, fov_axis, near, far = (
            "perspective", (0, 0, 1e308), (0, 0, -1e308), (0, 1, 0), 40, "y", 0.1, 100)

    with pytest.raises(RenderlabError) as info:
        camera_from_config(Cam, 8, 8)
    assert "\n" not in str(info.value) and str(info.value).startswith("camera: ")

