"""``renderlab explain`` writes every figure listed for the chosen method, as PNGs that
decode, plus explain.json naming them; the CLI prints one line per figure."""

import json

import numpy as np
import pytest
from PIL import Image

import renderlab
from renderlab.explain import FIGURES, explain, figures_for
from tests.helpers import CONFIGS, ROOT

SMALL = ["image.width=48", "image.height=36"]


def _check_written(out, doc, method):
    names = figures_for(method)
    assert tuple(doc["figures"]) == names
    files = {p.name for p in out.iterdir()}
    assert files == set(doc["figures"].values()) | {"explain.json"}
    assert json.loads((out / "explain.json").read_text()) == doc
    for name, filename in doc["figures"].items():
        with Image.open(out / filename) as im:
            assert im.format == "PNG" and im.size[0] > 100 and im.size[1] > 50, name
            im.load()


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_every_config_writes_the_figures_of_its_chosen_method(path, tmp_path):
    scene = renderlab.load_scene(path, SMALL)
    doc = explain(scene, tmp_path / "ex", reference=False)
    assert doc["visibility"] == scene.render.visibility
    _check_written(tmp_path / "ex", doc, scene.render.visibility)


@pytest.mark.parametrize("method", sorted(FIGURES))
def test_every_method_writes_its_figures(method, tmp_path):
    scene = renderlab.load_scene(ROOT / "configs/coloured-lights.yaml",
                                 SMALL + [f"render.visibility={method}"])
    doc = explain(scene, tmp_path / "ex", reference=False)
    _check_written(tmp_path / "ex", doc, method)
    assert doc[method if FIGURES[method] else "backface"]


def test_cli_prints_one_line_per_figure_and_any_order(tmp_path, capsys):
    from renderlab.cli import main

    out = tmp_path / "cli"
    code = main(["explain", "--out", str(out), str(ROOT / "configs/coloured-lights.yaml"),
                 "render.visibility=scanline", *SMALL, "--row", "7"])
    assert code == 0
    lines = capsys.readouterr().out.splitlines()
    doc = json.loads((out / "explain.json").read_text())
    assert len(lines) == len(doc["figures"]) + 1
    for line, filename in zip(lines, doc["figures"].values()):
        assert line.startswith(f"{out}/{filename}: ")
    assert doc["scanline"]["row"] == 7


def test_a_row_outside_the_image_is_one_line_error(tmp_path, capsys):
    from renderlab.cli import main

    code = main(["explain", str(ROOT / "configs/coloured-lights.yaml"), *SMALL,
                 "render.visibility=scanline", "--row", "36", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "--row 36" in err[0] and "0..35" in err[0]
    assert not (tmp_path / "x").exists()


def test_a_sweep_scene_is_told_to_explain_one_point(tmp_path, capsys):
    from renderlab.cli import main

    sweep = ROOT / "configs/experiments/samples.yaml"
    code = main(["explain", str(sweep), *SMALL, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1
    assert f"renderlab explain {sweep} sweep=null render.visibility=zbuffer" in err[0]
    assert "renderlab render" not in err[0] and not (tmp_path / "x").exists()
    # and the suggested command works
    assert main(["explain", str(sweep), *SMALL, "sweep=null", "render.visibility=zbuffer",
                 "--out", str(tmp_path / "y")]) == 0


def test_ordinals_in_figure_captions():
    from renderlab.explain.backface import _ordinal

    assert [_ordinal(n) for n in (1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 101, 111, 112)] == [
        "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd", "101st",
        "111th", "112th"]


def test_help_has_an_example():
    from renderlab.cli import _parser

    sub = _parser()._subparsers._group_actions[0].choices["explain"]
    assert "renderlab explain configs/" in sub.format_help()


def test_shading_reference_is_labelled_honestly(tmp_path):
    scene = renderlab.load_scene(ROOT / "configs/spheres-shading.yaml", SMALL)
    doc = explain(scene, tmp_path / "ex", reference=False)
    ref = doc["shading"]["reference"]
    assert ref["kind"] == "stand-in" and "16 samples" in ref["label"]
    # one shared colour scale; Phong misses less of the highlight than Gouraud, Gouraud
    # less than flat (errors against Phong at 16 samples, computed again here)
    m = doc["shading"]["methods"]
    assert m["flat"]["mean_abs_error"] > m["gouraud"]["mean_abs_error"] \
        > m["phong"]["mean_abs_error"]
    from renderlab.explain.shading import with_shading

    a = renderlab.render(with_shading(scene, "gouraud")).image
    b = renderlab.render(with_shading(scene, "phong", 16)).image
    assert np.isclose(np.abs(a.astype(np.float64) - b).mean(),
                      m["gouraud"]["mean_abs_error"], rtol=1e-9)
    assert doc["shading"]["error_scale"] >= max(v["mean_abs_error"] for v in m.values())


def test_a_failed_write_leaves_nothing_and_is_one_line(tmp_path, monkeypatch):
    import errno

    from renderlab.io import atomic
    from renderlab.io.outputs import OutputError

    out = tmp_path / "ex"
    scene = renderlab.load_scene(ROOT / "configs/coloured-lights.yaml", SMALL)
    explain(scene, out, reference=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = atomic._fdopen
    calls = []

    def full_disk(fd):
        calls.append(fd)
        if len(calls) == 3:
            import os
            os.close(fd)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(atomic, "_fdopen", full_disk)
    scene2 = renderlab.load_scene(ROOT / "configs/coloured-lights.yaml",
                                  SMALL + ["render.shading=flat"])
    with pytest.raises(OutputError) as exc:
        explain(scene2, out, reference=False)
    assert "\n" not in str(exc.value) and str(out) in str(exc.value)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before   # the old set, intact
