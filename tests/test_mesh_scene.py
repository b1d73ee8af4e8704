"""A mesh file is a scene too, and ``camera.fit`` frames the objects' bounding sphere."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

import renderlab
from renderlab.cli import main
from renderlab.config.loader import load_scene, scene_from_dict
from renderlab.config.mesh_scene import looks_curved, mesh_scene_data
from renderlab.errors import SceneError
from renderlab.scene.camera import FIT_MARGIN

ROOT = Path(__file__).resolve().parent.parent
HOUSE = ROOT / "configs/meshes/house.obj"
TINY = ["image.width=40", "image.height=30"]
#: Far from the origin, so the default camera (origin [0, 0, 5] looking at the origin)
#: would not see it at all.
FAR = np.array([1000.0, -400.0, 2500.0])


@pytest.fixture
def far_ball(tmp_path) -> Path:
    ball = trimesh.creation.icosphere(subdivisions=3, radius=50.0)
    ball.apply_translation(FAR)
    path = tmp_path / "ball.ply"
    ball.export(path)
    return path


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl", ".glb"])
def test_render_a_mesh_file_of_any_format(tmp_path, monkeypatch, suffix):
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=3.0)
    mesh.apply_translation([10, 5, -7])
    path = tmp_path / f"model{suffix}"
    mesh.export(path)
    monkeypatch.chdir(tmp_path)
    assert main(["render", path.name, *TINY]) == 0
    out = tmp_path / "out" / "model"                       # out/<stem>/
    assert {"image.png", "image.exr", "run.json"} <= {p.name for p in out.iterdir()}
    rec = json.loads((out / "run.json").read_text())
    scene = rec["scene"]
    assert scene["name"] == "model" and scene["camera"]["fit"] is True
    assert [light["type"] for light in scene["lights"]] == ["ambient", "point"]
    assert scene["objects"][0]["smooth"] is True                   # a curved surface
    fit = rec["stats"]["camera_fit"]
    assert np.allclose(fit["centre"], [10, 5, -7], atol=1e-6)
    assert fit["radius"] == pytest.approx(3.0, rel=0.02)


def test_the_default_scene_is_lit_and_framed():
    scene = load_scene(HOUSE, TINY)
    result = renderlab.render(scene)
    covered = result.object_id >= 0
    assert 0.1 < covered.mean() < 0.9
    assert not (covered[0].any() or covered[-1].any() or covered[:, 0].any()
                or covered[:, -1].any())
    lit = result.image[covered].mean(axis=1)
    assert lit.max() > 0.3 and lit.min() > 0.05             # key light and ambient
    assert scene.objects[0].smooth is False                 # a house: faceted, flat shading
    assert scene.render.shading == "flat"


def test_curvature_decides_smooth_normals():
    assert looks_curved(*_arrays(trimesh.creation.torus(2, 0.6)))           # quads, curved
    assert looks_curved(*_arrays(trimesh.creation.icosphere(3)))
    assert not looks_curved(*_arrays(trimesh.creation.box().subdivide().subdivide()))
    assert not looks_curved(*_arrays(trimesh.creation.icosahedron()))       # too few


def _arrays(mesh):
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def test_print_scene_writes_yaml_that_loads_back(tmp_path, monkeypatch, capsys):
    (tmp_path / "meshes").mkdir()
    shutil.copy(HOUSE, tmp_path / "meshes" / "house.obj")
    monkeypatch.chdir(tmp_path)
    assert main(["render", "meshes/house.obj", "--print-scene", "image.width=48"]) == 0
    text = capsys.readouterr().out
    assert not (tmp_path / "out").exists()                  # nothing rendered
    assert text.startswith("# renderlab's default scene") and "fit: true" in text
    saved = tmp_path / "house.yaml"
    saved.write_text(text)
    assert main(["validate", str(saved)]) == 0
    from_yaml = load_scene(saved, ["image.height=36"])
    from_mesh = load_scene(tmp_path / "meshes" / "house.obj", ["image.width=48",
                                                              "image.height=36"])
    assert from_yaml.objects[0].shape.path == "meshes/house.obj"
    assert np.array_equal(renderlab.render(from_yaml).image, renderlab.render(from_mesh).image)


def test_print_scene_of_a_yaml_scene_applies_overrides(capsys, tmp_path):
    scene = ROOT / "configs/depth-buffer-s1-s2.yaml"
    assert main(["render", "--print-scene", str(scene), "render.shading=gouraud"]) == 0
    text = capsys.readouterr().out
    saved = tmp_path / "s.yaml"
    saved.write_text(text)
    assert load_scene(saved).render.shading == "gouraud"
    assert main(["render", str(scene), "--print-scene", "image.width=0"]) == 1  # validated


# --------------------------------------------------------------------------- camera.fit
def _fit_scene(path: Path, camera: dict, size=(64, 48), objects=None) -> dict:
    return {"image": {"width": size[0], "height": size[1]}, "camera": camera,
            "materials": {"m": {"kd": 0.8}},
            "objects": objects or [{"name": "ball", "shape": {"type": "mesh",
                                                              "path": str(path)},
                                    "material": "m", "smooth": True}],
            "lights": [{"type": "ambient", "intensity": 0.3}]}


@pytest.mark.parametrize("camera,size", [
    ({"origin": [0, 0, 5], "target": [0, 0, 0], "fit": True}, (64, 48)),        # wide
    ({"origin": [0, 0, 5], "target": [0, 0, 0], "fit": True}, (40, 64)),        # tall
    ({"origin": [3, 2, 1], "target": [0, 0, 0], "fov": 70, "fov_axis": "x", "fit": True},
     (48, 48)),
    ({"type": "orthographic", "origin": [1, 1, 1], "target": [0, 0, 0], "height": 1,
      "fit": True}, (64, 40)),
])
def test_fit_frames_a_far_mesh_with_a_margin(far_ball, camera, size):
    scene = scene_from_dict(_fit_scene(far_ball, camera, size))
    result = renderlab.render(scene)
    covered = result.object_id >= 0
    h, w = covered.shape
    rows, cols = np.flatnonzero(covered.any(axis=1)), np.flatnonzero(covered.any(axis=0))
    assert len(rows) and len(cols)
    # a margin on every side, and the sphere fills the narrower side to within 1 / margin
    assert rows[0] >= 1 and cols[0] >= 1 and rows[-1] <= h - 2 and cols[-1] <= w - 2
    extent = max((rows[-1] - rows[0] + 1) / h, (cols[-1] - cols[0] + 1) / w)
    assert 0.6 / FIT_MARGIN < extent <= 1.0 / FIT_MARGIN + 2.0 / min(h, w)
    # centred, and the view direction kept
    cy, cx = (rows[0] + rows[-1] + 1) / 2, (cols[0] + cols[-1] + 1) / 2
    assert abs(cy - h / 2) <= 1.5 and abs(cx - w / 2) <= 1.5
    fit = result.stats["camera_fit"]
    d0 = np.subtract(camera["target"], camera["origin"])
    d1 = np.subtract(fit["target"], fit["origin"])
    assert np.allclose(d0 / np.linalg.norm(d0), d1 / np.linalg.norm(d1), atol=1e-12)
    assert np.allclose(fit["target"], FAR, atol=1e-6)
    assert fit["near"] < np.linalg.norm(d1) - fit["radius"] < fit["far"]


def test_without_fit_the_far_mesh_is_not_seen(far_ball):
    data = _fit_scene(far_ball, {"origin": [0, 0, 5], "target": [0, 0, 0]})
    assert not (renderlab.render(scene_from_dict(data)).object_id >= 0).any()


def test_fit_to_named_objects(far_ball):
    objects = [{"name": "ball", "shape": {"type": "mesh", "path": str(far_ball)},
                "material": "m"},
               {"name": "box", "shape": {"type": "cube"}, "material": "m"}]
    cam = {"origin": [0, 0, 5], "target": [0, 0, 0]}
    only_box = renderlab.render(scene_from_dict(_fit_scene(far_ball, dict(cam, fit=["box"]),
                                                           objects=objects)))
    ids = only_box.object_id
    assert (ids == 1).mean() > 0.2 and not (ids == 0).any()
    assert np.allclose(only_box.stats["camera_fit"]["centre"], 0, atol=1e-12)
    both = renderlab.render(scene_from_dict(_fit_scene(far_ball, dict(cam, fit=True),
                                                       objects=objects)))
    assert (both.object_id == 0).any()
    with pytest.raises(SceneError, match=r"camera.fit: unknown object 'bx' \(did you mean 'box'"):
        scene_from_dict(_fit_scene(far_ball, dict(cam, fit=["bx"]), objects=objects))
    with pytest.raises(SceneError, match="camera.fit: expected true, false or a non-empty list"):
        scene_from_dict(_fit_scene(far_ball, dict(cam, fit=3), objects=objects))


def test_fit_given_near_and_far_are_kept(far_ball):
    cam = {"origin": [0, 0, 5], "target": [0, 0, 0], "near": 0.5, "far": 1e6, "fit": True}
    result = renderlab.render(scene_from_dict(_fit_scene(far_ball, cam)))
    assert result.stats["camera_fit"]["near"] == 0.5 and result.stats["camera_fit"]["far"] == 1e6


def test_mesh_scene_data_is_plain_data():
    data = mesh_scene_data(HOUSE)
    assert data["objects"][0]["shape"] == {"type": "mesh", "path": "house.obj"}
    assert json.loads(json.dumps(data)) == data
    assert scene_from_dict(data, source=HOUSE).name == "house"


def test_the_reference_frames_the_same_camera(tmp_path, far_ball):
    """The Mitsuba reference of a fitted camera sees the mesh where renderlab does."""
    root = tmp_path / "refs"
    assert main(["reference", str(far_ball), "image.width=32", "image.height=24",
                 "reference.spp=4", "--root", str(root)]) == 0
    assert main(["compare", str(far_ball), "image.width=32", "image.height=24",
                 "reference.spp=4", "--root", str(root), "--out", str(tmp_path / "c")]) == 0
    metrics = json.loads((tmp_path / "c" / "metrics.json").read_text())
    assert metrics["visibility"]["mismatch_fraction"] < 0.03
    assert metrics["image"]["rmse"] < 0.05
