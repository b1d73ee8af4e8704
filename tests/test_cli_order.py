"""The command line takes options and overrides in any order, for every subcommand, and
every subcommand's --help shows examples."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from renderlab.cli import _parser, main
from renderlab.config.overrides import parse_override
from renderlab.io.images import read_exr

ROOT = Path(__file__).resolve().parent.parent
SCENE = str(ROOT / "configs/depth-buffer-s1-s2.yaml")
TINY = ["image.width=16", "image.height=12"]
SUBCOMMANDS = ("render", "validate", "reference", "compare", "sweep", "batch", "report", "explain",
               "lab", "color")


def _orders(positional: list, options: list) -> list[list]:
    """The same arguments with the options first, last, and in the middle."""
    head, tail = positional[:1], positional[1:]
    return [options + positional, positional + options, head + options + tail,
            tail + options + head]


def test_every_subcommand_is_covered_here():
    sub = _parser()._subparsers._group_actions[0].choices
    assert set(sub) == set(SUBCOMMANDS)


def _exr(folder: Path):
    exr = read_exr(folder / "image.exr")
    return exr["RGB"], exr["Z"]


def test_render_overrides_before_and_after_out(tmp_path):
    results = []
    for k in range(4):
        argv = _orders([SCENE, "render.shading=flat", *TINY], ["--out", str(tmp_path / str(k))])[k]
        assert main(["render", *argv]) == 0, argv
        rec = json.loads((tmp_path / str(k) / "run.json").read_text())
        results.append((rec["scene"], rec["methods"], *_exr(tmp_path / str(k))))
    first = results[0]
    assert first[0]["image"]["width"] == 16 and first[1]["shading"] == ["flat"]
    for other in results[1:]:
        assert other[0] == first[0] and other[1] == first[1]
        assert np.array_equal(other[2], first[2]) and np.array_equal(other[3], first[3])


def test_the_issue_example_no_longer_fails(tmp_path):
    """``renderlab render SCENE --out DIR render.shading=flat`` was "unrecognized arguments"."""
    assert main(["render", SCENE, "--out", str(tmp_path), "render.shading=gouraud"]) == 0
    rec = json.loads((tmp_path / "run.json").read_text())
    assert rec["methods"]["shading"] == ["gouraud"]


def test_validate_in_any_order(tmp_path, capsys):
    for argv in _orders([SCENE, "render.visibility=abuffer"], []):
        assert main(["validate", *argv]) == 0, argv
    errors = set()
    for argv in _orders([SCENE, "image.width=0"], []):
        assert main(["validate", *argv]) == 1
        errors.add(capsys.readouterr().err)
    assert len(errors) == 1 and "image.width" in errors.pop()


def test_reference_in_any_order(tmp_path, capsys):
    metas = []
    positional = [SCENE, "image.width=12", "image.height=9", "reference.spp=2"]
    for k in range(4):
        root = tmp_path / str(k)
        argv = _orders(positional, ["--root", str(root), "--force"])[k]
        assert main(["reference", *argv]) == 0, argv
        assert "rendered" in capsys.readouterr().out
        (folder,) = [p for p in root.iterdir() if p.is_dir()]
        meta = json.loads((folder / "meta.json").read_text())
        metas.append((folder.name, meta["hash"]))
    assert len(set(metas)) == 1 and metas[0][0].startswith("depth-buffer-s1-s2-")


def test_compare_in_any_order(tmp_path, capsys):
    refs = ["--root", str(ROOT / "references")]
    metrics = []
    for k in range(4):
        argv = _orders([SCENE, "render.shading=gouraud"], ["--out", str(tmp_path / str(k)),
                                                           *refs])[k]
        assert main(["compare", *argv]) == 0, argv
        assert "nothing rendered" in capsys.readouterr().out
        m = json.loads((tmp_path / str(k) / "metrics.json").read_text())
        metrics.append(json.dumps({"image": m["image"], "visibility": m["visibility"]},
                                  sort_keys=True))
    assert len(set(metrics)) == 1


def test_sweep_in_any_order(tmp_path):
    summaries = []
    for k in range(4):
        argv = _orders([SCENE, "render.shading=flat,gouraud", *TINY],
                       ["--out", str(tmp_path / str(k))])[k]
        assert main(["sweep", *argv]) == 0, argv
        s = json.loads((tmp_path / str(k) / "sweep.json").read_text())
        summaries.append([(p["id"], p["methods"]) for p in s["points"]])
        rgb = [_exr(tmp_path / str(k) / p["id"])[0] for p in s["points"]]
        summaries[-1].append([float(x.sum()) for x in rgb])
    assert all(s == summaries[0] for s in summaries) and len(summaries[0]) == 3


def test_color_in_any_order(capsys):
    outs = set()
    for argv in (["rgb", "0", "0", "255", "--to", "cmyk"], ["--to", "cmyk", "rgb", "0", "0", "255"],
                 ["rgb", "--to", "cmyk", "0", "0", "255"], ["rgb", "0", "--to", "cmyk", "0", "255"]):
        assert main(["color", *argv]) == 0, argv
        outs.add(capsys.readouterr().out)
    assert len(outs) == 1 and "C 100 %" in outs.pop()


def test_lab_in_any_order(monkeypatch):
    """``lab`` serves (tests/lab/test_lab_command.py); here only what it is handed."""
    import renderlab.lab.command as command

    seen = []
    monkeypatch.setattr(command, "lab_command", lambda *a: seen.append(a) or 0)
    for argv in _orders(["configs", "image.width=48"], ["--port", "0", "--out", "o"]):
        assert main(["lab", *argv]) == 0, argv
    assert len(seen) == 4 and all(a == seen[0] for a in seen)
    assert seen[0] == ([Path("configs")], ["image.width=48"], 0, Path("o"), Path("references"))


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_unknown_option_is_one_line_with_a_hint(command, capsys):
    assert main([command, "rgb" if command == "color" else SCENE, "--oot", "x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--oot" in err[0] and f"renderlab {command} --help" in err[0]


def test_unknown_option_suggests_the_close_one(capsys):
    assert main(["render", SCENE, "render.shading=flat", "--outt", "x"]) == 2
    assert "did you mean --out?" in capsys.readouterr().err


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_help_shows_examples(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "examples:" in out and f"renderlab {command} " in out.split("examples:", 1)[1]


# --------------------------------------------------------------------------- '=' in a value
def test_override_value_may_hold_equals_signs(tmp_path):
    """``objects[0].shape.path=meshes/a=b.obj`` splits at the first '=': the path is the key,
    the rest (with its '=') the value. Splitting at the last '=' must fail this test."""
    assert parse_override("objects[0].shape.path=meshes/a=b.obj") == (
        ["objects", 0, "shape", "path"], "meshes/a=b.obj")
    (tmp_path / "meshes").mkdir()
    shutil.copy(ROOT / "configs/meshes/house.obj", tmp_path / "meshes" / "a=b.obj")
    (tmp_path / "meshes" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "s.yaml"
    scene.write_text("""\
image: {width: 16, height: 12}
camera: {origin: [3.5, 2.5, 4.5], target: [0, 0.6, 0]}
materials: {m: {kd: 0.7}}
objects: [{name: mesh, shape: {type: mesh, path: meshes/tri.obj}, material: m}]
lights: [{type: ambient, intensity: 0.5}]
""")
    out = tmp_path / "o"
    assert main(["render", str(scene), "objects[0].shape.path=meshes/a=b.obj",
                 "--out", str(out)]) == 0
    rec = json.loads((out / "run.json").read_text())
    assert rec["scene"]["objects"][0]["shape"]["path"] == "meshes/a=b.obj"
    assert rec["stats"]["faces"] == 16          # the house's triangles, not the triangle's
    # the same in a sweep choice (first '=' too), and the mesh file itself as a scene
    assert main(["sweep", str(scene), "objects[0].shape.path=meshes/a=b.obj,meshes/tri.obj",
                 "--out", str(tmp_path / "sw")]) == 0
    faces = sorted(json.loads((p / "run.json").read_text())["stats"]["faces"]
                   for p in (tmp_path / "sw").iterdir() if p.is_dir())
    assert faces == [1, 16]
    assert main(["render", str(tmp_path / "meshes" / "a=b.obj"), *TINY,
                 "--out", str(tmp_path / "m")]) == 0
