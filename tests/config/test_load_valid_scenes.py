"""Loading valid scenes: the minimal one, every key of the scene-format example, aliases,
YAML 1.2 scalars, ``name`` / ``scene_dir`` defaults and ``scene_from_dict``."""

from pathlib import Path

import pytest

from renderlab.config import (
    Scene,
    load_scene,
    scene_dir,
    scene_from_dict,
    scene_source,
    validate_files,
)

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "scene-format.md"

#: A scene holding nearly every key of the format at once (the orthographic camera's
#: ``height`` beside the perspective keys: each camera test keeps its own).
DOC_EXAMPLE = """\
name: spheres-phong            # optional; defaults to the file's stem
image:
  width: 640                   # pixels
  height: 480
  background: [0.02, 0.02, 0.03]   # linear RGB
camera:
  type: perspective            # perspective | orthographic
  origin: [0, 1.5, 6]
  target: [0, 0, 0]
  up: [0, 1, 0]
  fov: 40                      # degrees, perspective only
  fov_axis: y                  # x | y
  height: 4.0                  # orthographic only: world-space height of the view
  near: 0.1
  far: 100
materials:
  red:   {ka: [0.8, 0.1, 0.1], kd: [0.8, 0.1, 0.1], ks: [0.4, 0.4, 0.4], shininess: 40}
  glass: {kd: [0.2, 0.3, 0.9], opacity: 0.4}        # opacity < 1 needs the A-buffer
  floor: {kd: 0.6}                                   # a scalar means grey; ka defaults to kd, ks to 0
objects:
  - name: ball
    shape: {type: sphere, subdivisions: 4}           # icosphere; also uv_sphere{stacks, slices}
    material: red
    smooth: true                                     # vertex normals for Gouraud / Phong
    transform:                                       # applied scale, then rotate, then translate
      scale: 1.0                                     # number or [sx, sy, sz]
      rotate: {axis: [0, 1, 0], angle: 30}           # degrees
      translate: [0, 1, 0]
  - {name: ground, shape: {type: plane, size: [10, 10]}, material: floor}
  - {shape: {type: cube}, material: glass, transform: {translate: [2, 0.5, 0]}}
  - {shape: {type: mesh, path: meshes/bunny.obj}, material: red}     # OBJ / PLY / STL / glTF, relative to this file
  - shape:                                           # polygons written out, as in the course's exercises
      type: polygons
      vertices: [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]]
      faces: [[0, 3, 1], [0, 2, 3]]
    material: floor
    # other primitives: cylinder{segments}, cone{segments}, torus{major, minor, segments, rings}
    # canonical forms, before the transform: sphere and uv_sphere radius 1 at the origin; cube
    # [-1, 1]^3 (as Mitsuba's); plane in the xz-plane facing +y, spanning +-size/2; cylinder and
    # cone along +y, radius 1, y in [-1, 1]; torus in the xz-plane. Polygons and primitives face
    # outward / counter-clockwise as seen from their front.
lights:
  - {type: ambient, intensity: [0.1, 0.1, 0.1]}                                  # Ia
  - {type: point, position: [3, 4, 5], intensity: [20, 20, 20], attenuation: [0, 0, 1]}   # fatt = 1/(a0 + a1 d + a2 d^2)
  - {type: directional, direction: [-1, -1, -0.5], intensity: [0.6, 0.6, 0.6]}   # the course's parallel source
  - {type: area, center: [0, 5, 0], u: [1, 0, 0], v: [0, 0, 1], radiance: [4, 4, 4], samples: 16}  # distributed source
    # a rectangle spanning center +- u/2 +- v/2 (area |u x v|), emitting radiance L from the side u x v
    # points to (here -y, downwards), one-sided like Mitsuba's area emitter; samples = sub-lights N
render:
  visibility: zbuffer          # backface_only | zbuffer | scanline | depth_sort | area_subdivision | abuffer
  backface_culling: auto       # auto | on | off   (auto: on for closed meshes seen from outside)
  shading: phong               # flat | gouraud | phong | fast_phong
  specular: phong              # phong (R.V) | blinn (N.H)
  samples: 1                   # sub-pixel samples per pixel (anti-aliasing; A-buffer coverage)
  depth_cue: {near: 2, far: 12, min: 0.25, max: 1.0}   # optional
  shadows: false               # the course model has none (false reads as none)
output:
  formats: [png, exr]          # png | exr | tiff_cmyk
  color_model: rgb             # rgb | cmyk (CMYK separations via colour-science)
reference:
  kind: textbook               # textbook | analytic | physical
  spp: 256
expect:                        # optional accuracy gates, checked by reports
  max_rmse: 0.02
  max_visibility_mismatch: 0.001   # fraction of pixels whose visible surface differs from the reference
sweep:                         # optional: one job per point of the cross product
  render.shading: [flat, gouraud, phong, fast_phong]
  render.visibility: [zbuffer, scanline, depth_sort, area_subdivision, abuffer]
"""

OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def _as_perspective(text: str) -> str:
    """The example's camera has both cameras' keys; keep the perspective ones."""
    return "\n".join(l for l in text.splitlines() if "orthographic only" not in l) + "\n"


def _as_orthographic(text: str) -> str:
    out = []
    for line in text.splitlines():
        if "perspective only" in line or line.strip().startswith("fov_axis:"):
            continue
        out.append(line.replace("type: perspective ", "type: orthographic"))
    return "\n".join(out) + "\n"


def _with_mesh(tmp_path: Path, text: str) -> str:
    (tmp_path / "meshes").mkdir(exist_ok=True)
    (tmp_path / "meshes" / "bunny.obj").write_text(OBJ)
    assert "meshes/bunny.obj" in text
    return text


def test_minimal_scene(write, minimal):
    path = write(minimal, "tiny-scene.yaml")
    scene = load_scene(path)
    assert isinstance(scene, Scene)
    assert scene.name == "tiny-scene"                      # defaults to the file's stem
    assert (scene.image.width, scene.image.height) == (64, 48)
    assert scene.objects[0].shape.type == "sphere"
    assert scene.materials["red"].kd == (0.8, 0.1, 0.1)
    assert scene_source(scene) == path.absolute()
    assert scene_dir(scene) == path.parent.absolute()


def test_name_given_wins_over_stem(write, minimal):
    assert load_scene(write("name: mine\n" + minimal)).name == "mine"


def test_source_survives_model_copy(write, minimal):
    scene = load_scene(write(minimal))
    assert scene_source(scene.model_copy(update={"name": "x"})) == scene_source(scene)


def test_source_is_a_public_field_but_not_a_scene_key(write, minimal, problems):
    path = write(minimal)
    scene = load_scene(path, ["image.width=5"])
    assert scene.source == path.absolute() and scene.base_dir == path.parent.absolute()
    assert "source" not in scene.model_dump() and "source" not in repr(scene)  # run.json, hashes
    bad = write("source: /elsewhere.yaml\n" + minimal, "bad.yaml")
    assert problems(load_scene, bad) == [f"{bad}:1:1: unknown key 'source'"]
    assert problems(load_scene, path, ["source=/elsewhere.yaml"]) == [
        f"{path}: override 'source=/elsewhere.yaml': unknown key 'source'"]


def test_doc_example_every_key_parses(tmp_path, write):
    scene = load_scene(write(_with_mesh(tmp_path, _as_perspective(DOC_EXAMPLE))))
    assert scene.name == "spheres-phong"
    assert scene.image.background == (0.02, 0.02, 0.03)
    cam = scene.camera
    assert (cam.type, cam.fov, cam.fov_axis, cam.near, cam.far) == ("perspective", 40, "y", 0.1, 100)
    m = scene.materials
    assert m["red"].shininess == 40 and m["glass"].opacity == 0.4
    assert m["floor"].kd == (0.6, 0.6, 0.6) and m["floor"].ambient == m["floor"].kd
    assert [o.shape.type for o in scene.objects] == ["sphere", "plane", "cube", "mesh", "polygons"]
    ball = scene.objects[0]
    assert ball.smooth and ball.shape.subdivisions == 4
    assert ball.transform.scale == (1, 1, 1) and ball.transform.rotations[0].angle == 30
    assert scene.objects[1].shape.size == (10, 10)
    assert scene.objects[4].shape.faces == [[0, 3, 1], [0, 2, 3]]
    assert [l.type for l in scene.lights] == ["ambient", "point", "directional", "area"]
    assert scene.lights[1].attenuation == (0, 0, 1) and scene.lights[3].samples == 16
    r = scene.render
    assert (r.visibility, r.backface_culling, r.shading, r.specular, r.samples, r.shadows) == (
        "zbuffer", "auto", "phong", "phong", 1, "none")
    assert (r.depth_cue.near, r.depth_cue.far, r.depth_cue.min, r.depth_cue.max) == (2, 12, 0.25, 1)
    assert scene.output.formats == ["png", "exr"] and scene.output.color_model == "rgb"
    assert (scene.reference.kind, scene.reference.spp) == ("textbook", 256)
    assert scene.expect.max_rmse == 0.02 and scene.expect.max_visibility_mismatch == 0.001
    assert scene.sweep["render.shading"] == ["flat", "gouraud", "phong", "fast_phong"]


def test_doc_example_orthographic_camera(tmp_path, write):
    scene = load_scene(write(_with_mesh(tmp_path, _as_orthographic(DOC_EXAMPLE))))
    assert scene.camera.type == "orthographic" and scene.camera.height == 4.0


def test_documented_example_parses(tmp_path, write):
    """The repository's own scene-format page: its complete scene (the first YAML block)
    validates as printed, with the mesh it names beside it."""
    block = DOC.read_text().split("```yaml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "meshes").mkdir(exist_ok=True)
    (tmp_path / "meshes" / "house.obj").write_text(
        (REPO / "configs" / "meshes" / "house.obj").read_text())
    scene = load_scene(write(block))
    assert {o.shape.type for o in scene.objects} >= {"plane", "sphere", "cube", "mesh",
                                                     "polygons"}
    assert {light.type for light in scene.lights} == {"ambient", "point", "directional", "area"}


def test_repository_configs_are_valid():
    paths = sorted((REPO / "configs").glob("**/*.yaml"))
    assert paths, "configs/ has no scenes"
    assert validate_files(paths) == []


def test_validate_files_collects_problems(write, minimal):
    good = write(minimal, "good.yaml")
    bad = write(minimal.replace("width: 64", "width: -1"), "bad.yaml")
    assert validate_files([good]) == []
    out = validate_files([good, bad, good.parent / "missing.yaml"])
    assert len(out) == 2
    assert out[0].startswith(f"{bad}:1:9: image.width: expected an integer > 0, found -1")
    assert out[1].startswith(f"{good.parent / 'missing.yaml'}: cannot read")


def test_yaml12_scalars(write, minimal):
    text = minimal + "render: {backface_culling: on}\nreference: {kind: analytic}\n"
    text = text.replace("{shape: {type: sphere}, material: red}",
                        "{shape: {type: sphere}, material: red, name: 2024-01-02, smooth: true}")
    text = text.replace("materials:", "expect: {max_rmse: 1e-3}\nmaterials:")
    scene = load_scene(write(text))
    assert scene.render.backface_culling == "on"        # not the YAML 1.1 boolean True
    assert scene.objects[0].name == "2024-01-02"          # not a date
    assert scene.objects[0].smooth is True
    assert scene.expect.max_rmse == pytest.approx(1e-3)  # exponent without a dot is a number


def test_anchors_aliases_and_merge_keys(write):
    scene = load_scene(write("""\
        image: {width: 8, height: 8}
        camera: {type: perspective, origin: [0, 0, 5], target: [0, 0, 0]}
        materials:
          base: &base {kd: 0.5, ks: 0.2}
          shiny: {<<: *base, shininess: 90}
        objects:
          - &ball {shape: {type: sphere}, material: base}
          - *ball
        """))
    assert scene.materials["shiny"].ks == (0.2, 0.2, 0.2)
    assert scene.materials["shiny"].shininess == 90
    assert scene.objects[0] == scene.objects[1]


def test_scene_from_dict(minimal, tmp_path, monkeypatch):
    import yaml
    data = yaml.safe_load(minimal)
    scene = scene_from_dict(data)
    assert scene.name is None and scene_source(scene) is None
    monkeypatch.chdir(tmp_path)
    assert scene_dir(scene) == tmp_path
    named = scene_from_dict(data, source=tmp_path / "sub" / "from-python.yaml")
    assert named.name == "from-python"
    assert scene_dir(named) == tmp_path / "sub"
    assert scene_from_dict(data, overrides=["image.width=5"]).image.width == 5
    assert data["image"]["width"] == 64                    # the caller's data is not modified


def test_scene_is_frozen(write, minimal):
    import pydantic
    scene = load_scene(write(minimal))
    with pytest.raises(pydantic.ValidationError):
        scene.image.width = 3


def test_camera_type_defaults_to_perspective(write, minimal):
    scene = load_scene(write(minimal.replace("{type: perspective, ", "{")))
    assert scene.camera.type == "perspective" and scene.camera.fov == 40
