"""The report's time against error, end to end: a samples sweep reported from its results
folder, Mitsuba's measured curve beside it, the time plotted (files not written), an empty
folder refused, an unchanged rerun against its own baseline, and the page in Chromium."""

import json
import os
import re
import subprocess
import time
from pathlib import Path

import pytest

from renderlab.cli import main

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "configs/experiments/samples.yaml"
SMALL = ["image.width=96", "image.height=72"]
CHROMIUM = "/usr/bin/chromium"


def _files(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns
            for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def sweep_report(tmp_path_factory):
    """A samples sweep (depth buffer and A-buffer at 1, 4 and 16 samples), then the report
    of its folder, with Mitsuba's curve."""
    tmp = tmp_path_factory.mktemp("time_error")
    refs, sweep, rep = tmp / "refs", tmp / "sweep", tmp / "rep"
    assert main(["sweep", str(SAMPLES), *SMALL, "--out", str(sweep), "--root", str(refs),
                 "--compare", "--repeat", "5"]) == 0
    before = _files(sweep)
    code = main(["report", str(sweep), "--out", str(rep), "--root", str(refs)])
    return {"code": code, "sweep": sweep, "rep": rep, "refs": refs, "before": before,
            "results": json.loads((rep / "results.json").read_text())}


def test_a_sweep_folder_is_reported_without_rendering(sweep_report):
    assert sweep_report["code"] == 0
    rows = sweep_report["results"]["rows"]
    assert sorted(r["point_id"] for r in rows) == sorted(
        f"visibility={v},samples={s}" for v in ("zbuffer", "abuffer") for s in (1, 4, 16))
    assert all(r["status"] == "from results" for r in rows)
    assert _files(sweep_report["sweep"]) == sweep_report["before"]   # nothing rendered


def test_mitsuba_curve_is_measured_not_scored_against_itself(sweep_report):
    (section,) = sweep_report["results"]["sweeps"]
    curve = section["mitsuba"]
    assert [c["spp"] for c in curve] == [1, 4, 16, 64, 256]
    errors = [c["rmse"]["median"] for c in curve]
    times = [c["time"]["median_s"] for c in curve]
    assert all(e > 0 for e in errors)
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    # 256 spp does 16x the work of 16 spp and 256x that of 1 spp: overheads cannot hide it
    assert times[4] > times[2] > times[0], times
    assert section["reference"]["spp"] >= 16 * 256
    assert 0 < section["reference"]["noise_rmse"] < errors[-1]


def test_renderlab_times_are_the_medians_of_their_repeats(sweep_report):
    """Each point's plotted time is the spread of its own five timed renders (a time
    comparison between points would be a wall-clock assertion on a shared machine)."""
    import statistics

    pts = {p["point_id"]: p for p in sweep_report["results"]["sweeps"][0]["points"]}
    assert len(pts) == 6
    for point_id, p in pts.items():
        t = p["time"]
        runs = t["samples_s"]
        assert t["n"] == len(runs) == 5, point_id
        assert all(r > 0 for r in runs), (point_id, runs)
        assert t["median_s"] == pytest.approx(statistics.median(runs)), (point_id, t)
        assert (t["min_s"], t["max_s"]) == pytest.approx((min(runs), max(runs))), point_id


def test_every_point_gets_an_equal_error_entry_or_a_bound(sweep_report):
    table = sweep_report["results"]["sweeps"][0]["table"]
    assert len(table) == 6
    for row in table:
        for m in ("rmse", "relmse", "flip"):
            ee = row[m]["equal_error"]
            assert ee["bound"] or (ee["mitsuba_s"] > 0 and
                                   ee["speedup_interval"][0] <= ee["speedup"]
                                   <= ee["speedup_interval"][1]), (row["point_id"], m, ee)


def test_the_plotted_time_excludes_writing(tmp_path, monkeypatch):
    """A writer slowed by 0.3 s leaves the render time alone and shows in write_s."""
    import renderlab.io.outputs as outputs
    from renderlab.batch.jobs import Job, run_job

    def run(name):
        job = Job(str(SAMPLES), tuple(SMALL) + (("sweep", None),), None,
                  str(tmp_path / name), name)
        assert run_job(job, compare=False, repeat=3)["status"] == "ok"
        return json.loads((tmp_path / name / "run.json").read_text())["timing"]

    plain = run("plain")
    real = outputs.write_png

    def slow_png(*a, **k):
        time.sleep(0.3)
        return real(*a, **k)

    monkeypatch.setattr(outputs, "write_png", slow_png)
    slow = run("slow")
    assert slow["write_s"] >= 0.3 > plain["write_s"]
    assert slow["render"]["max_s"] < 0.3
    assert slow["render"]["n"] == plain["render"]["n"] == 3


def test_an_empty_folder_is_one_line_and_exit_1(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty"), "--out", str(tmp_path / "rep")]) == 1
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and "nothing to report" in err[0]


def test_a_run_json_naming_no_scene_is_listed_without_gates(tmp_path):
    """A crafted run.json (no scene file read, a NaN time) is listed, not loaded as a
    scene, and its time is no figure."""
    (tmp_path / "res" / "a").mkdir(parents=True)
    (tmp_path / "res" / "a" / "run.json").write_text(
        '{"timing": {"render": {"median_s": NaN}}}')
    assert main(["report", str(tmp_path / "res"), "--out", str(tmp_path / "rep"),
                 "--no-mitsuba-curve"]) == 0
    (row,) = json.loads((tmp_path / "rep" / "results.json").read_text())["rows"]
    assert row["gates"] == [] and row["render_s"] is None


def test_an_unchanged_rerun_marks_no_regression(tmp_path):
    # the same runs reported again against their own results: identical times and errors
    # (a second render's times would move with the machine's load: no test of timing)
    scene = ROOT / "configs/depth-buffer-s1-s2.yaml"
    args = [str(scene), "image.width=48", "image.height=32", "--root", str(tmp_path / "refs"),
            "--no-mitsuba-curve"]
    assert main(["report", *args, "--out", str(tmp_path / "a")]) == 0
    assert main(["report", str(tmp_path / "a" / "runs"), "--no-mitsuba-curve",
                 "--root", str(tmp_path / "refs"), "--out", str(tmp_path / "b"),
                 "--baseline", str(tmp_path / "a" / "results.json")]) == 0
    before = json.loads((tmp_path / "a" / "results.json").read_text())
    res = json.loads((tmp_path / "b" / "results.json").read_text())
    (row,), (old,) = res["rows"], before["rows"]
    assert row["render_s"] is not None and row["render_s"] == old["render_s"]
    assert res["baseline"]["regressions"] == []


def test_the_page_in_a_1400_px_window(sweep_report, tmp_path):
    if not Path(CHROMIUM).exists():
        if os.environ.get("RENDERLAB_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{CHROMIUM} missing and RENDERLAB_REQUIRE_BROWSER=1")
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium)")
    rep = sweep_report["rep"]
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--window-size=1400,900",
             "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
             "--virtual-time-budget=5000", "--dump-dom", (rep / "index.html").as_uri()]
    dom = subprocess.run([CHROMIUM, *flags], capture_output=True, text=True,
                         timeout=120).stdout
    body = re.search(r"<body([^>]*)>", dom).group(1)
    loaded = int(re.search(r'data-images-loaded="(\d+)"', body).group(1))
    total = int(re.search(r'data-images="(\d+)"', body).group(1))
    width = int(re.search(r'data-width="(\d+)"', body).group(1))
    assert total >= 7 and loaded == total      # six points' images and the sweep's plot
    assert width <= 1400
    (section,) = sweep_report["results"]["sweeps"]
    assert section["plot"] and section["plot"] in dom
    legend = section["plot_legend"]
    assert {"zbuffer + phong", "abuffer + phong"} <= set(legend)
    assert any(entry.startswith("Mitsuba 3") for entry in legend)
