"""renderlab report: results.json / results.csv / index.html, --check gates, percentiles,
--baseline regressions, and the page in headless Chromium."""

import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from renderlab.cli import main
from renderlab.metrics.image import abs_error_percentiles

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "configs/depth-buffer-s1-s2.yaml"
TINY = ["image.width=24", "image.height=16"]
CHROMIUM = "/usr/bin/chromium"


def _scene_with_gate(tmp_path, gate: str) -> Path:
    text = SCENE.read_text().rstrip() + f"\nexpect: {{{gate}}}\n"
    path = tmp_path / "scenes" / "gated.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text.replace("name: depth-buffer-s1-s2", "name: gated"))
    return path


def test_percentiles_are_of_the_per_pixel_error():
    ref = np.zeros((10, 10, 3))
    test = np.zeros((10, 10, 3))
    test[0, :5] = 3.0          # 5 of 100 pixels have error 3
    p = abs_error_percentiles(test, ref)
    assert p["p50_abs_error"] == 0 and p["p99_abs_error"] == pytest.approx(3.0)
    assert 0 <= p["p95_abs_error"] <= 3.0


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    scene = _scene_with_gate(tmp, "p95_abs_error: 1.0, max_rmse: 1.0")
    out = tmp / "rep"
    code = main(["report", str(scene), *TINY, "--out", str(out), "--root", str(tmp / "refs"),
                 "--check", "--no-mitsuba-curve"])
    return tmp, scene, out, code


def test_report_writes_results_and_a_self_contained_page(report):
    tmp, scene, out, code = report
    assert code == 0
    res = json.loads((out / "results.json").read_text())
    (row,) = res["rows"]
    for k in ("rmse", "p50_abs_error", "p95_abs_error", "p99_abs_error", "max_abs_error"):
        assert row["metrics"][k] is not None
    assert {g["gate"] for g in row["gates"]} == {"p95_abs_error", "max_rmse"}
    assert all(g["passed"] for g in row["gates"])
    assert "p95_abs_error" in (out / "results.csv").read_text().splitlines()[0]
    page = (out / "index.html").read_text()
    assert "http" not in page and "<script>" in page and "<style>" in page
    for src in re.findall(r"src='([^']+)'", page):
        assert (out / src).is_file() and (out / src).stat().st_size > 0
    assert "image-rendering:pixelated" in page and "data-srcs" in page


def test_check_fails_on_a_too_strict_gate(tmp_path, capsys):
    scene = _scene_with_gate(tmp_path, "p95_abs_error: 0.0000001, max_rmse: 0.000001")
    code = main(["report", str(scene), *TINY, "--out", str(tmp_path / "rep"),
                 "--root", str(tmp_path / "refs"), "--check", "--no-mitsuba-curve"])
    assert code == 1
    err = capsys.readouterr().err
    assert "expect.max_rmse" in err
    # without --check the report is still written and the exit is 0
    assert main(["report", str(scene), *TINY, "--out", str(tmp_path / "rep"),
                 "--root", str(tmp_path / "refs"), "--no-mitsuba-curve"]) == 0


def test_baseline_marks_regressions(report, tmp_path):
    from renderlab.report.results import compare_baseline

    _, _, out, _ = report
    res = json.loads((out / "results.json").read_text())
    base = json.loads(json.dumps(res))
    row = base["rows"][0]
    row["metrics"]["rmse"] = row["metrics"]["rmse"] / 10     # we got much worse
    rows = json.loads(json.dumps(res["rows"]))

    def spread(samples):
        return {"median_s": sorted(samples)[len(samples) // 2], "min_s": min(samples),
                "max_s": max(samples), "n": len(samples), "samples_s": samples}

    # the times set, not measured: a shared machine's spread must not hide the regression
    fast = [0.010, 0.011, 0.012, 0.011, 0.010]
    row["render_s"] = spread(fast)
    rows[0]["render_s"] = spread([t * 3 + 0.005 for t in fast])      # and 3x slower
    found = compare_baseline(rows, base)
    whats = {f["what"] for f in found}
    assert "rmse" in whats and "render" in whats
    assert compare_baseline(res["rows"], res) == []


def test_sweep_plot_and_pareto():
    from renderlab.report.sweeps import pareto_front
    from renderlab.report.tradeoff import equal_error_time

    assert pareto_front([(1, 5), (2, 1), (3, 2), (0.5, 9)]) == [3, 0, 1]
    curve = [(1.0, 0.1), (4.0, 0.05), (16.0, 0.025)]
    assert equal_error_time(curve, 0.05) == pytest.approx(4.0)
    assert equal_error_time(curve, 0.001) is None


def _browser_dom(page: Path, tmp: Path) -> str:
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             f"--user-data-dir={tmp / 'chromium-profile'}", "--virtual-time-budget=5000",
             "--dump-dom", page.resolve().as_uri()]
    return subprocess.run([CHROMIUM, *flags], capture_output=True, text=True,
                          timeout=120).stdout


def test_page_in_headless_chromium(report, tmp_path):
    if not Path(CHROMIUM).exists():
        if os.environ.get("RENDERLAB_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{CHROMIUM} missing and RENDERLAB_REQUIRE_BROWSER=1")
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium); "
                    "set RENDERLAB_REQUIRE_BROWSER=1 to make this a failure")
    _, _, out, _ = report
    dom = _browser_dom(out / "index.html", tmp_path)
    body = re.search(r"<body([^>]*)>", dom).group(1)
    loaded = int(re.search(r'data-images-loaded="(\d+)"', body).group(1))
    total = int(re.search(r'data-images="(\d+)"', body).group(1))
    rows = json.loads(re.search(r'data-table-rows="([^"]*)"', body).group(1)
                      .replace("&quot;", '"'))
    res = json.loads((out / "results.json").read_text())
    assert total >= 1 and loaded == total
    assert rows == [len(res["rows"])]
