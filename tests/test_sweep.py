"""Sweeps: points from the scene's ``sweep:`` and the command line, one job each, with one
geometry build and one reference shared by the points that can share them."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.cli import main
from renderlab.config.loader import load_scene, scene_from_dict
from renderlab.config.sweep import MAX_ID_LENGTH, MAX_POINTS, parse_choice, sweep_points
from renderlab.errors import RenderlabError, SceneError
from renderlab.plan import make_plan
from renderlab.registry import SHADING, VISIBILITY
from renderlab.sweep import check_sweep, run_sweep

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "configs/depth-buffer-s1-s2.yaml"
EXPERIMENTS = sorted((ROOT / "configs/experiments").glob("*.yaml"))
TINY = ["image.width=16", "image.height=12"]


def _records(folder: Path) -> dict:
    return {p.parent.name: json.loads(p.read_text()) for p in folder.glob("*/run.json")}


# --------------------------------------------------------------------------- a 2 x 2 sweep
def test_a_2x2_sweep_gives_4_records_with_the_right_methods(tmp_path, capsys):
    code = main(["sweep", str(SCENE), "render.shading=flat,gouraud",
                 "render.visibility=zbuffer,scanline", *TINY, "--out", str(tmp_path)])
    assert code == 0
    records = _records(tmp_path)
    assert sorted(records) == sorted(f"shading={s},visibility={v}" for s in ("flat", "gouraud")
                                     for v in ("zbuffer", "scanline"))
    for pid, rec in records.items():
        want = dict(part.split("=") for part in pid.split(","))
        assert rec["methods"]["visibility"] == want["visibility"]
        assert rec["methods"]["shading"] == [want["shading"]]
        assert rec["scene"]["render"]["shading"] == want["shading"]
        assert rec["scene"]["image"]["width"] == 16 and rec["scene"]["sweep"] is None
        assert {"image.png", "image.exr", "run.json"} <= {
            p.name for p in (tmp_path / pid).iterdir()}
        assert rec["stats"]["sweep"]["point_id"] == pid
    summary = json.loads((tmp_path / "sweep.json").read_text())
    assert [p["id"] for p in summary["points"]] == [
        "shading=flat,visibility=zbuffer", "shading=flat,visibility=scanline",
        "shading=gouraud,visibility=zbuffer", "shading=gouraud,visibility=scanline"]
    assert all(p["status"] == "ok" and p["total_s"] > 0 for p in summary["points"])
    assert summary["failed"] == 0


def test_the_scene_sweep_block_is_expanded(tmp_path):
    text = SCENE.read_text() + "sweep:\n  render.shading: [flat, gouraud]\n"
    scene = tmp_path / "s.yaml"
    scene.write_text(text)
    assert main(["sweep", str(scene), *TINY, "render.visibility=zbuffer,scanline",
                 "--out", str(tmp_path / "o")]) == 0
    assert len(_records(tmp_path / "o")) == 4


# --------------------------------------------------------------------------- sweep_points
def _scene(**extra):
    data = {"image": {"width": 8, "height": 8},
            "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
            "materials": {"m": {"kd": 0.5}},
            "objects": [{"name": "a", "shape": {"type": "cube"}, "material": "m"}],
            "lights": [{"type": "ambient", "intensity": 0.1}]}
    data.update(extra)
    return scene_from_dict(data)


def test_points_are_the_cross_product_in_axis_order():
    scene = _scene(sweep={"render.shading": ["flat", "phong"], "render.samples": [1, 4]})
    pts = sweep_points(scene, ["image.width=16"])
    assert [p.point_id for p in pts] == ["shading=flat,samples=1", "shading=flat,samples=4",
                                         "shading=phong,samples=1", "shading=phong,samples=4"]
    assert pts[3].choices == (("render.shading", "phong"), ("render.samples", 4))
    # the plain override first, then the point's choices, then the sweep cleared
    assert pts[3].overrides == (("image.width", 16), ("render.shading", "phong"),
                                ("render.samples", 4), ("sweep", None))
    assert [p.index for p in pts] == [0, 1, 2, 3]
    assert sweep_points(scene, ["image.width=16"]) == pts           # a pure function


def test_a_choice_on_an_axis_replaces_it_and_adds_new_axes_after():
    scene = _scene(sweep={"render.shading": ["flat", "phong", "gouraud"]})
    assert [p.point_id for p in sweep_points(scene, ["render.shading=gouraud"])] == [
        "shading=gouraud"]
    pts = sweep_points(scene, [("render.visibility", ["zbuffer", "scanline"])])
    assert len(pts) == 6 and pts[1].point_id == "shading=flat,visibility=scanline"


def test_all_lists_the_stage_from_the_registry():
    scene = _scene()
    vis = sweep_points(scene, ["render.visibility=all"])
    assert [p.choices[0][1] for p in vis] == list(VISIBILITY.names())
    for path in ("render.shading", "objects[0].shading"):
        pts = sweep_points(scene, [f"{path}=all"])
        assert [p.choices[0][1] for p in pts] == list(SHADING.names())
    assert [p.choices[0][1] for p in sweep_points(scene, ["render.specular=all"])] == [
        "phong", "blinn"]
    assert [p.choices[0][1] for p in sweep_points(scene, ["objects[0].smooth=all"])] == [
        False, True]
    # in the YAML too, and repeats are dropped
    pts = sweep_points(_scene(sweep={"render.shading": ["flat", "all"]}))
    assert [p.choices[0][1] for p in pts] == list(SHADING.names())
    with pytest.raises(SceneError, match="'all' lists the methods"):
        sweep_points(scene, ["image.width=all"])


def test_a_registered_method_joins_all():
    from renderlab.registry import Method

    method = Method("toy_vis", "visibility", VISIBILITY["zbuffer"].run,
                    "toy: a test method")
    VISIBILITY.register(method)
    try:
        pts = sweep_points(_scene(), ["render.visibility=all"])
        assert "visibility=toy_vis" in [p.point_id for p in pts]
    finally:
        VISIBILITY.unregister("toy_vis")


def test_choices_split_at_top_level_commas():
    assert parse_choice("render.shading=flat,gouraud") == ("render.shading", ["flat", "gouraud"])
    assert parse_choice("lights[0].intensity=[1, 1, 1],[2, 2, 2]") == (
        "lights[0].intensity", [[1, 1, 1], [2, 2, 2]])
    assert parse_choice("objects[0].shape.path='a,b.obj'") == ("objects[0].shape.path",
                                                               ["a,b.obj"])
    assert parse_choice("objects[0].shape.path=meshes/a=b.obj") == (
        "objects[0].shape.path", ["meshes/a=b.obj"])
    for bad in ("render.shading", "render.shading=flat,,phong", "=flat"):
        with pytest.raises(ValueError):
            parse_choice(bad)


@pytest.mark.parametrize("values", [
    ["meshes/a.obj", "../../etc/passwd", "a b.obj", "x" * 200],
    [[1, 1, 1], [0.5, 2, 3]],
    [1, "1"],                                   # different values that read alike
    ["..", ".", "/"],
])
def test_point_ids_are_filesystem_safe_unique_and_deterministic(values):
    scene = _scene()
    pts = sweep_points(scene, [("objects[0].name", values), ("render.shading", ["flat"])])
    ids = [p.point_id for p in pts]
    assert len(set(ids)) == len(ids) == len(values)
    for pid in ids:
        assert "/" not in pid and "\\" not in pid and ".." not in pid and "\0" not in pid
        assert len(pid) <= MAX_ID_LENGTH and pid not in (".", "")
        assert re.fullmatch(r"[A-Za-z0-9._,=+-]+", pid)
    assert ids == [p.point_id for p in sweep_points(scene, [("objects[0].name", values),
                                                            ("render.shading", ["flat"])])]


def test_readable_ids_and_colliding_labels():
    pts = sweep_points(_scene(), [("objects[0].shading", ["flat", "phong"]),
                                  ("render.shading", ["gouraud", "phong"])])
    assert pts[0].point_id == "objects.0.shading=flat,render.shading=gouraud"
    assert sweep_points(_scene())[0].point_id == "default"      # no axes: one point


def test_bad_sweeps_are_one_line_each():
    with pytest.raises(SceneError) as exc:
        sweep_points(_scene(), ["render.shading"])
    assert "choice 'render.shading'" in str(exc.value)
    with pytest.raises(SceneError, match=r"more than 10000"):
        sweep_points(_scene(), [("lights[0].intensity", list(range(MAX_POINTS // 10))),
                                ("render.samples", list(range(11)))])


# --------------------------------------------------------------------------- validation
def test_every_point_is_validated_and_the_error_names_the_value(tmp_path, capsys):
    scene = tmp_path / "s.yaml"
    scene.write_text(SCENE.read_text() + "sweep:\n  render.samples: [1, 3]\n")
    problems = check_sweep(scene)
    assert len(problems) == 1 and "sweep point samples=3" in problems[0]
    assert "render.samples=3" in problems[0] and "samples must be one of" in problems[0]
    assert main(["validate", str(scene)]) == 1
    assert "samples=3" in capsys.readouterr().err
    # the failing point is reported in one line, the other renders; exit 1
    assert main(["sweep", str(scene), *TINY, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert any(line.startswith("renderlab: error: point samples=3: ") for line in err)
    assert "Traceback" not in "\n".join(err)
    assert list(_records(tmp_path / "o")) == ["samples=1"]
    summary = json.loads((tmp_path / "o" / "sweep.json").read_text())
    assert [p["status"] for p in summary["points"]] == ["ok", "failed"]
    assert "render.samples=3" in summary["points"][1]["error"]


def test_a_point_the_plan_refuses_fails_alone(tmp_path, capsys):
    glass = tmp_path / "glass.yaml"
    glass.write_text(SCENE.read_text().replace("s1: {kd: [0.9, 0.2, 0.2]}",
                                               "s1: {kd: [0.9, 0.2, 0.2], opacity: 0.5}")
                     .replace("visibility: zbuffer", "visibility: abuffer"))
    code = main(["sweep", str(glass), "render.visibility=zbuffer,abuffer", *TINY,
                 "--out", str(tmp_path / "o")])
    assert code == 1
    assert "point visibility=zbuffer: " in capsys.readouterr().err
    assert list(_records(tmp_path / "o")) == ["visibility=abuffer"]


def test_render_of_a_sweep_scene_says_to_use_sweep(tmp_path, capsys):
    scene = tmp_path / "s.yaml"
    scene.write_text(SCENE.read_text() + "sweep:\n  render.shading: [flat, gouraud]\n")
    assert main(["render", str(scene), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "renderlab sweep" in err and "Traceback" not in err
    # one point with its overrides renders as an ordinary scene
    assert main(["render", str(scene), "sweep=null", "render.shading=gouraud", *TINY,
                 "--out", str(tmp_path / "o")]) == 0


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.name)
def test_experiment_sweeps_validate_every_point(path):
    scene = load_scene(path)
    assert scene.sweep
    with pytest.raises(RenderlabError, match="renderlab sweep"):
        make_plan(scene)
    assert check_sweep(path) == []


def test_the_experiments_exist():
    names = {p.stem for p in EXPERIMENTS}
    assert {"visibility-methods", "shading-methods", "samples"} <= names
    vis = sweep_points(load_scene(ROOT / "configs/experiments/visibility-methods.yaml"))
    assert [p.choices[0][1] for p in vis] == list(VISIBILITY.names())
    shade = sweep_points(load_scene(ROOT / "configs/experiments/shading-methods.yaml"))
    assert [p.choices[0][1] for p in shade] == list(SHADING.names())
    samples = sweep_points(load_scene(ROOT / "configs/experiments/samples.yaml"))
    assert {(dict(p.choices)["render.visibility"], dict(p.choices)["render.samples"])
            for p in samples} == {(v, s) for v in ("zbuffer", "abuffer") for s in (1, 4, 16)}


# --------------------------------------------------------------------------- reuse
def test_points_share_one_geometry_build_and_the_plan_says_so(tmp_path):
    summary = run_sweep(SCENE, ["render.shading=flat,gouraud",
                                "render.visibility=zbuffer,scanline", *TINY],
                        tmp_path)
    assert summary["geometry_builds"] == 1
    first, *rest = summary["points"]
    assert first["geometry"] == {"built": True, "reused_from": None,
                                 "shared_with": [p["id"] for p in rest]}
    records = _records(tmp_path)
    steps = {s["stage"]: s for s in records[first["id"]]["plan"]["steps"]}
    assert steps["geometry"]["ran"] and "geometry" in records[first["id"]]["timings_s"]
    for p in rest:
        assert p["geometry"]["reused_from"] == first["id"]
        steps = {s["stage"]: s for s in records[p["id"]]["plan"]["steps"]}
        assert steps["geometry"]["ran"] is False
        assert f"reused: built for point {first['id']}" in steps["geometry"]["why"]
        assert "geometry" not in records[p["id"]]["timings_s"]


def test_a_reused_geometry_renders_the_same_image():
    scene = load_scene(SCENE, ["render.shading=gouraud", "render.visibility=scanline", *TINY])
    own = renderlab.render(scene)
    other = renderlab.render(load_scene(SCENE, ["render.shading=flat", *TINY]))
    shared = renderlab.render(scene, geometry=other.geometry, geometry_from="point x")
    assert np.array_equal(own.image, shared.image) and np.array_equal(own.depth, shared.depth)
    assert {s.stage: s for s in shared.plan.steps}["geometry"].why.startswith("reused")


def test_geometry_changes_build_again_and_references_split(tmp_path):
    summary = run_sweep(SCENE, ["objects[0].smooth=false,true", "render.shading=flat,phong",
                                *TINY], tmp_path)
    assert summary["geometry_builds"] == 2
    by_id = {p["id"]: p for p in summary["points"]}
    assert by_id["smooth=true,shading=phong"]["geometry"]["reused_from"] == \
        "smooth=true,shading=flat"
    # smooth changes the normals the reference uses: two references, two points each
    assert sorted(len(g["points"]) for g in summary["reference_groups"]) == [2, 2]


def test_renderlab_only_choices_share_the_committed_reference(tmp_path):
    """Shading / visibility points of a scene as written: the reference hash is the scene's,
    so they all use references/<name>/ (committed and current: nothing is rendered)."""
    summary = run_sweep(SCENE, ["render.shading=flat,gouraud"], tmp_path, compare=True,
                        root=ROOT / "references")
    (group,) = summary["reference_groups"]
    assert Path(group["folder"]).name == "depth-buffer-s1-s2" and len(group["points"]) == 2
    for p in summary["points"]:
        assert p["reference"]["status"] == "cached"
        assert p["metrics"]["rmse"] is not None and p["metrics"]["rmse"] < 0.05
        assert (tmp_path / p["id"] / "compare" / "metrics.json").exists()
    rec = _records(tmp_path)["shading=gouraud"]
    ref_step = {s["stage"]: s for s in rec["plan"]["steps"]}["reference"]
    assert ref_step["ran"] and "shared with 1 other point(s): shading=flat" in ref_step["why"]


def test_dry_run_writes_nothing(tmp_path, capsys):
    assert main(["sweep", str(SCENE), "render.visibility=all", "--dry-run",
                 "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert not (tmp_path / "o").exists()
    assert f"{len(VISIBILITY.names())} point(s), 1 geometry build(s), 1 reference(s)" in out
