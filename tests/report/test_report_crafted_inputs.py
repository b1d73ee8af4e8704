"""The report trusts nothing it reads: in a real sweep's folder, crafted run.json and
metrics.json files (a script in a number, wrong types, not JSON, truncated) leave their run
out with one warning line naming the file and the field, never a traceback, and nothing of
them reaches the page unescaped; a baseline of the wrong shape is refused in one line, exit
2; an image from outside the report and reference folders (a reference.path elsewhere, a
``..`` path, a symbolic link in the folder) is neither read nor copied, and the page says
so."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from renderlab.cli import main
from renderlab.report.image_roots import WITHHELD
from tests.helpers import ROOT

TINY = ["image.width=32", "image.height=24"]
SCRIPT = "<script>alert(1)</script>"
POINTS = ("samples=1", "samples=4", "samples=8")
#: Bytes no renderlab file holds: found in the report's folder, they were copied there.
SECRET = b"\x89PNG-not-really-KNOWN-SECRET-BYTES-4f1c"


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A real sweep (three points, compared against one small reference), copied by each
    test."""
    base = tmp_path_factory.mktemp("crafted")
    code = main(["sweep", str(ROOT / "configs/spheres-shading.yaml"), *TINY,
                 "render.samples=1,4,8", "reference.spp=4", "--out", str(base / "sweep"),
                 "--root", str(base / "refs"), "--compare", "--repeat", "1"])
    assert code == 0
    assert sorted(p.name for p in (base / "sweep").iterdir() if p.is_dir()) == list(POINTS)
    return base


@pytest.fixture
def case(made, tmp_path):
    """This test's own copy: ``sweep/`` (the results), ``refs/`` (the reference root),
    ``outside/`` (neither), and where the report goes."""
    shutil.copytree(made, tmp_path / "c", symlinks=True)
    c = tmp_path / "c"
    outside = tmp_path / "outside"
    outside.mkdir()
    # the sweep's metrics.json name the reference by its original place: point them here
    for m in (c / "sweep").glob("*/compare/metrics.json"):
        data = json.loads(m.read_text())
        data["reference"]["path"] = str(c / "refs" / Path(data["reference"]["path"]).name)
        m.write_text(json.dumps(data))
    return {"sweep": c / "sweep", "refs": c / "refs", "outside": outside, "rep": c / "rep"}


def _args(case, *extra):
    return ["report", str(case["sweep"]), "--out", str(case["rep"]), "--root",
            str(case["refs"]), "--no-mitsuba-curve", *extra]


def _edit(path: Path, change) -> None:
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def _warnings(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln.startswith("renderlab: warning: ")]


def _results(case) -> dict:
    return json.loads((case["rep"] / "results.json").read_text())


def _output_bytes(folder: Path) -> bytes:
    return b"".join(p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file())


def test_an_honest_folder_gives_every_run_every_image_and_no_warning(case, capsys):
    assert main(_args(case)) == 0
    err = capsys.readouterr().err
    assert _warnings(err) == [] and _results(case)["warnings"] == []
    rows = _results(case)["rows"]
    assert sorted(r["point_id"] for r in rows) == list(POINTS)
    page = (case["rep"] / "index.html").read_text()
    assert WITHHELD not in page
    for p in POINTS:
        stem = f"spheres-shading-{p.replace('=', '_')}"
        for view in ("render", "reference", "error"):
            assert (case["rep"] / "img" / f"{stem}_{view}.png").stat().st_size > 0


def test_scripts_in_numbers_leave_the_run_out_and_never_reach_the_page(case):
    """A real process: run.json's total_s and timings_s and metrics.json's rmse hold a
    script; both runs are left out, a warning names each file and field, exit 0."""
    run = case["sweep"] / "samples=1" / "run.json"
    metrics = case["sweep"] / "samples=4" / "compare" / "metrics.json"

    def script_times(d):
        d["total_s"] = SCRIPT
        d["timings_s"]["shade"] = SCRIPT

    _edit(run, script_times)
    _edit(metrics, lambda d: d["image"].update(rmse=SCRIPT))
    proc = subprocess.run([sys.executable, "-m", "renderlab", *_args(case)],
                          capture_output=True, text=True, timeout=300, env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    lines = _warnings(proc.stderr)
    assert len(lines) == 2, lines
    (on_run,) = [ln for ln in lines if str(run) in ln]
    (on_metrics,) = [ln for ln in lines if str(metrics) in ln]
    assert "total_s: expected a number, found a string" in on_run
    assert "timings_s.shade: expected a number, found a string" in on_run
    assert "image.rmse: expected a number, found a string" in on_metrics
    assert "alert" not in proc.stderr                  # no value of the file is echoed
    for out in ("index.html", "results.json", "results.csv"):
        assert "<script>alert" not in (case["rep"] / out).read_text()
    assert [r["point_id"] for r in _results(case)["rows"]] == ["samples=8"]


def test_strings_the_report_shows_are_escaped(case, capsys):
    """Text fields of the right type are shown, escaped: a scene name, a method, a
    stage name that is markup."""
    run = case["sweep"] / "samples=1" / "run.json"

    def markup(d):
        d["name"] = SCRIPT
        d["methods"]["visibility"] = "<img src=x onerror=alert(2)>"
        d["timings_s"] = {"<b onmouseover=alert(3)>": 0.001}
        d["timing"]["stages"] = {}

    _edit(run, markup)
    assert main(_args(case)) == 0
    assert _warnings(capsys.readouterr().err) == []
    page = (case["rep"] / "index.html").read_text()
    assert "<script>alert" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    assert "<img src=x" not in page and "&lt;img src=x onerror=alert(2)&gt;" in page
    assert "<b onmouseover" not in page and "&lt;b onmouseover=alert(3)&gt; ms" in page


CRAFTS = {
    "a list for total_s": ("run.json", lambda p: _edit(p, lambda d: d.update(total_s=[1, 2])),
                           "total_s: expected a number, found a list"),
    "a dict for rmse": ("compare/metrics.json",
                        lambda p: _edit(p, lambda d: d["image"].update(rmse={"a": 1})),
                        "image.rmse: expected a number, found an object"),
    "NaN in metrics.json": ("compare/metrics.json", lambda p: p.write_text(
        p.read_text().replace('"rmse": ', '"rmse": NaN, "was": ', 1)),
                            "image.rmse: expected a finite number, found NaN or inf"),
    "a number for name": ("run.json", lambda p: _edit(p, lambda d: d.update(name=3)),
                          "name: expected a string, found a number"),
    "a negative time": ("run.json", lambda p: _edit(p, lambda d: d.update(total_s=-1)),
                        "total_s: expected at least 0"),
    "a string for a spread": ("run.json",
                              lambda p: _edit(p, lambda d: d["timing"].update(render="fast")),
                              "timing.render: expected an object, found a string"),
    "run.json a list": ("run.json", lambda p: p.write_text("[1, 2, 3]"),
                        "expected a JSON object, found a list"),
    "metrics.json a string": ("compare/metrics.json", lambda p: p.write_text('"metrics"'),
                              "expected a JSON object, found a string"),
    "invalid JSON": ("run.json", lambda p: p.write_text("{'total_s': 1}"), "not JSON (line 1"),
    "a truncated file": ("compare/metrics.json",
                         lambda p: p.write_text(p.read_text()[:len(p.read_text()) // 2]),
                         "not JSON (line"),
    "an empty file": ("run.json", lambda p: p.write_text(""), "not JSON (line 1, column 1"),
    "binary garbage": ("run.json", lambda p: p.write_bytes(b"\xff\xfe\x00garbage"),
                       "not UTF-8 text"),
}


@pytest.mark.parametrize("craft", list(CRAFTS))
def test_wrong_types_leave_the_run_out_in_one_line(case, capsys, craft):
    name, change, words = CRAFTS[craft]
    target = case["sweep"] / "samples=4" / name
    change(target)
    assert main(_args(case)) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = _warnings(err)
    assert str(target) in line and words in line, line
    assert "left out" in line and ("render it again" in line or "compare it again" in line)
    res = _results(case)
    assert sorted(r["point_id"] for r in res["rows"]) == ["samples=1", "samples=8"]
    assert res["warnings"] == [line.removeprefix("renderlab: warning: ")]


def test_unknown_keys_are_ignored(case, capsys):
    _edit(case["sweep"] / "samples=4" / "run.json",
          lambda d: d.update(future_field={"any": ["shape"]}, total_s=0.5))
    _edit(case["sweep"] / "samples=4" / "compare" / "metrics.json",
          lambda d: d["image"].update(new_metric="text"))
    assert main(_args(case)) == 0
    assert _warnings(capsys.readouterr().err) == []
    (row,) = [r for r in _results(case)["rows"] if r["point_id"] == "samples=4"]
    assert row["total_s"] == 0.5 and row["metrics"]["rmse"] > 0


def _baseline_of(case, capsys) -> Path:
    assert main(_args(case)) == 0
    capsys.readouterr()
    base = case["rep"].parent / "base.json"
    shutil.copy(case["rep"] / "results.json", base)
    shutil.rmtree(case["rep"])
    return base


BASELINES = {
    "rows not a list": (lambda d: d.update(rows={"a": 1}), "rows: expected a list, found an "
                                                           "object"),
    "a string metric": (lambda d: d["rows"][1]["metrics"].update(rmse="0.1"),
                        "rows[1].metrics.rmse: expected a number, found a string"),
    "a list for render_s": (lambda d: d["rows"][0].update(render_s=[0.1, 0.2]),
                            "rows[0].render_s: expected an object, found a list"),
    "a row without scene": (lambda d: d["rows"][2].pop("scene"), "rows[2].scene: missing"),
    "a row a number": (lambda d: d["rows"].append(7), "rows[3]: expected an object, found "
                                                      "a number"),
}


@pytest.mark.parametrize("craft", list(BASELINES))
def test_a_baseline_of_the_wrong_shape_is_refused_in_one_line(case, capsys, craft):
    base = _baseline_of(case, capsys)
    change, words = BASELINES[craft]
    _edit(base, change)
    assert main(_args(case, "--baseline", str(base))) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = err.strip().splitlines()
    assert line.startswith(f"renderlab: error: --baseline {base}: {words}"), line
    assert "results.json of an earlier renderlab report" in line
    assert not (case["rep"] / "index.html").exists()


@pytest.mark.parametrize("text", ["[1, 2]", "{\"rows\": [", "", "\xff"])
def test_a_baseline_that_is_not_a_results_json_is_refused_by_a_real_process(case, text):
    base = case["rep"].parent / "base.json"
    base.write_text(text, encoding="latin-1")
    proc = subprocess.run([sys.executable, "-m", "renderlab", *_args(case, "--baseline",
                                                                     str(base))],
                          capture_output=True, text=True, timeout=300, env=os.environ.copy())
    assert proc.returncode == 2, proc.stderr[-2000:]
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"renderlab: error: --baseline {base}: "), line


def _reference_png(case, point: str) -> Path:
    return case["rep"] / "img" / f"spheres-shading-{point.replace('=', '_')}_reference.png"


def _withheld_line(case, capsys, point: str, view: str, named: Path) -> str:
    assert main(_args(case)) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = _warnings(err)
    assert str(named) in line and f"{view} {WITHHELD}" in line, line
    page = (case["rep"] / "index.html").read_text()
    assert f"{case['sweep'] / point} [{point}]: {view} {WITHHELD}" in page
    assert _output_bytes(case["rep"]).count(SECRET) == 0
    return line


def test_a_reference_outside_both_folders_is_neither_read_nor_copied(case, capsys):
    """reference.path names a real reference folder, copied outside the reference root:
    without the check its image would be made into the page."""
    metrics = case["sweep"] / "samples=4" / "compare" / "metrics.json"
    ref = Path(json.loads(metrics.read_text())["reference"]["path"])
    shutil.copytree(ref, case["outside"] / "ref")
    _edit(metrics, lambda d: d["reference"].update(path=str(case["outside"] / "ref")))
    _withheld_line(case, capsys, "samples=4", "reference", metrics)
    assert not _reference_png(case, "samples=4").exists()
    assert _reference_png(case, "samples=1").is_file()         # the others are shown


@pytest.mark.parametrize("how", ["absolute", "dot-dot"])
def test_a_reference_path_to_a_file_outside_is_withheld(case, capsys, how):
    secret = case["outside"] / "passwd"
    secret.write_bytes(SECRET)
    metrics = case["sweep"] / "samples=8" / "compare" / "metrics.json"
    path = str(secret) if how == "absolute" else \
        f"{case['refs']}/../../{case['outside'].name}/passwd"
    assert Path(path).resolve() == secret.resolve()
    _edit(metrics, lambda d: d["reference"].update(path=path))
    _withheld_line(case, capsys, "samples=8", "reference", metrics)


def test_a_symlink_in_the_folder_pointing_outside_is_withheld(case, capsys):
    secret = case["outside"] / "image.png"
    shutil.copy(case["sweep"] / "samples=1" / "image.png", secret)
    with open(secret, "ab") as fh:
        fh.write(SECRET)                    # a PNG still, with bytes no render has
    link = case["sweep"] / "samples=1" / "image.png"
    link.unlink()
    link.symlink_to(secret)
    _withheld_line(case, capsys, "samples=1", "render", link)
    assert not (case["rep"] / "img" / "spheres-shading-samples_1_render.png").exists()


def test_a_reference_folder_with_a_link_out_is_withheld(case, capsys):
    """The reference folder is inside the root, but its reference.exr links outside."""
    metrics = case["sweep"] / "samples=1" / "compare" / "metrics.json"
    ref = Path(json.loads(metrics.read_text())["reference"]["path"])
    inner = case["refs"] / "linked"
    shutil.copytree(ref, inner)
    moved = case["outside"] / "reference.exr"
    shutil.move(inner / "reference.exr", moved)
    (inner / "reference.exr").symlink_to(moved)
    _edit(metrics, lambda d: d["reference"].update(path=str(inner)))
    _withheld_line(case, capsys, "samples=1", "reference", metrics)
    assert not _reference_png(case, "samples=1").exists()
