"""The command line: render writes complete files; bad input gives one-line errors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from renderlab.cli import main
from renderlab.io.images import read_exr

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "configs/depth-buffer-s1-s2.yaml"


def test_render_writes_png_exr_and_record(tmp_path, capsys):
    assert main(["render", str(SCENE), "image.width=40", "image.height=30",
                 "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"image.png", "image.exr", "run.json"}
    exr = read_exr(tmp_path / "image.exr")
    assert exr["RGB"].shape == (30, 40, 3) and exr["Z"].shape == (30, 40)
    assert np.isinf(exr["Z"]).any() and np.isfinite(exr["Z"]).any()
    rec = json.loads((tmp_path / "run.json").read_text())
    assert rec["scene"]["image"]["width"] == 40
    assert rec["methods"]["visibility"] == "zbuffer"
    assert {"geometry", "visibility", "shading"} <= set(rec["timings_s"])
    assert rec["versions"]["numba"]
    stages = {s["stage"]: s for s in rec["plan"]["steps"]}
    assert stages["depth_cue"]["ran"] is False and stages["depth_cue"]["why"]


def test_formats_are_respected(tmp_path):
    assert main(["render", str(SCENE), "output.formats=[exr]", "image.width=8",
                 "image.height=8", "--out", str(tmp_path)]) == 0
    assert not (tmp_path / "image.png").exists() and (tmp_path / "image.exr").exists()


def _write(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


GOOD = SCENE.read_text()


@pytest.mark.parametrize("edit,needle", [
    (("visibility: zbuffer", "visiblity: zbuffer"), "visiblity"),
    (("width: 200", "width: -3"), "width"),
    (("width: 200", "width: 0"), "width"),
    (("width: 200", "width: 100000"), "max_side"),
    (("height: 3}", "height: .nan}"), "height"),
    (("shading: flat", "shading: flatt"), "shading"),
    (("material: s1", "material: nope"), "nope"),
])
def test_bad_scene_one_line_error(tmp_path, capsys, edit, needle):
    path = _write(tmp_path, GOOD.replace(*edit))
    assert GOOD != path.read_text()
    assert main(["render", str(path), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert needle in err and "bad.yaml:" in err
    assert not (tmp_path / "o" / "image.png").exists()


def test_not_available_yet_is_one_line(tmp_path, capsys, monkeypatch):
    """A name the registry plans but has no method for validates, then stops in one line."""
    from renderlab.registry import SHADING

    monkeypatch.setitem(SHADING.planned, "toon", "cel shading")
    assert main(["render", str(SCENE), "render.shading=toon", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"renderlab: error: {SCENE}: not available yet: render.shading: toon"]
    assert not any(tmp_path.iterdir())


def test_batch_continues_after_a_bad_scene(tmp_path, capsys):
    bad = _write(tmp_path, GOOD.replace("visibility: zbuffer", "visiblity: zbuffer"))
    code = main(["render", str(bad), str(SCENE), "image.width=16", "image.height=12",
                 "--out", str(tmp_path / "o")])
    assert code == 1
    assert (tmp_path / "o" / "depth-buffer-s1-s2" / "image.png").exists()
    assert "1 of 2 scene(s) failed" in capsys.readouterr().err


def test_validate_exit_codes(tmp_path, capsys):
    assert main(["validate", str(SCENE)]) == 0
    bad = _write(tmp_path, GOOD.replace("visibility: zbuffer", "visiblity: zbuffer"))
    assert main(["validate", str(SCENE), str(bad)]) == 1


def test_missing_scene_file(tmp_path, capsys):
    assert main(["render", str(tmp_path / "nope.yaml")]) == 1
    err = capsys.readouterr().err
    assert "nope.yaml" in err and "Traceback" not in err


def test_python_m_renderlab_help():
    out = subprocess.run([sys.executable, "-m", "renderlab", "render", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "dotted.key=value" in out and "--out" in out


def test_reference_then_cached(tmp_path, capsys):
    args = ["reference", str(SCENE), "image.width=24", "image.height=18",
            "reference.spp=4", "--root", str(tmp_path)]
    assert main(args) == 0
    assert "rendered" in capsys.readouterr().out
    assert main(args) == 0
    assert "nothing rendered" in capsys.readouterr().out
    (folder,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert folder.name.startswith("depth-buffer-s1-s2-")  # overrides: a folder of its own
    assert {p.name for p in folder.iterdir()} == {
        "reference.exr", "aov.exr", "stderr.exr", "meta.json"}


def test_compare_uses_committed_reference_and_checks_expect(tmp_path, capsys):
    refs = ["--root", str(ROOT / "references")]
    ok = main(["compare", str(SCENE), "--out", str(tmp_path / "a")] + refs)
    out = capsys.readouterr().out
    assert ok == 0 and "nothing rendered" in out and "rmse" in out
    assert {"metrics.json", "error.png", "side_by_side.png"} <= {
        p.name for p in (tmp_path / "a").iterdir()}
    # an impossible gate fails the command and says which
    bad = main(["compare", str(SCENE), "expect.max_rmse=0", "render.shading=gouraud",
                "--out", str(tmp_path / "b")] + refs)
    assert bad == 1 and "expect.max_rmse" in capsys.readouterr().out


def test_reference_with_overrides_gets_its_own_folder(tmp_path, capsys):
    import shutil

    shutil.copytree(ROOT / "references" / "depth-buffer-s1-s2", tmp_path / "depth-buffer-s1-s2")
    assert main(["reference", str(SCENE), "--root", str(tmp_path)]) == 0
    assert "nothing rendered" in capsys.readouterr().out
    assert main(["reference", str(SCENE), "image.width=20", "image.height=15",
                 "reference.spp=4", "--root", str(tmp_path)]) == 0
    folders = sorted(p.name for p in tmp_path.iterdir() if p.is_dir())
    assert folders[0] == "depth-buffer-s1-s2" and len(folders) == 2
    assert folders[1].startswith("depth-buffer-s1-s2-")
    # the scene as written is still current: the variant did not overwrite it
    assert main(["reference", str(SCENE), "--root", str(tmp_path)]) == 0
    assert "nothing rendered" in capsys.readouterr().out


def test_validate_also_asks_the_plan(tmp_path, capsys):
    glass = _write(tmp_path, GOOD.replace("s1: {kd: [0.9, 0.2, 0.2]}",
                                          "s1: {kd: [0.9, 0.2, 0.2], opacity: 0.5}"))
    assert "opacity: 0.5" in glass.read_text()
    assert main(["validate", str(glass)]) == 1
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "render.visibility: abuffer" in err


def test_render_error_names_the_scene_file(tmp_path, capsys):
    glass = _write(tmp_path, GOOD.replace("s1: {kd: [0.9, 0.2, 0.2]}",
                                          "s1: {kd: [0.9, 0.2, 0.2], opacity: 0.5}"))
    assert main(["render", str(glass), "--out", str(tmp_path / "o")]) == 1
    assert f"{glass}: materials.s1.opacity" in capsys.readouterr().err


def test_unwritable_out_folder_is_one_line(tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    assert main(["render", str(SCENE), "--out", str(tmp_path / "afile")]) == 1
    err = capsys.readouterr().err
    assert "cannot write into" in err and "Traceback" not in err


def test_warnings_are_printed(tmp_path, capsys):
    flat = _write(tmp_path, GOOD.replace("[[-1.5, -0.8, 1], [0.5, -0.8, 1], [0.5, 0.8, 1], [-1.5, 0.8, 1]]",
                                         "[[-1.5, -0.8, 1], [0.5, -0.8, 1], [1.5, -0.8, 1], [-1.5, -0.8, 1]]"))
    assert main(["render", str(flat), "--out", str(tmp_path / "o")]) == 0
    assert "renderlab: warning:" in capsys.readouterr().err


def test_scene_path_with_equals_sign_is_a_scene(tmp_path):
    folder = tmp_path / "a=b"
    folder.mkdir()
    (folder / "s.yaml").write_text(GOOD)
    assert main(["render", str(folder / "s.yaml"), "image.width=8", "image.height=6",
                 "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "image.png").exists()
