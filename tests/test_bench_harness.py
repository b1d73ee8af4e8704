"""The benchmark harness (benchmarks/frame_time.py, bench_child.py, bench_report.py):
its case list, ratios, log-log slopes and tables, and one real case in a child process.
No time is asserted: only that the harness measures and reports what it says."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from benchmarks import frame_time
from benchmarks.bench_report import Printer
from renderlab.registry import SHADING, VISIBILITY


def test_cases_cover_every_method_and_scene_once():
    cases = frame_time.plan_cases(False, 3, frame_time.SECTIONS)
    keys = [frame_time._key(c) for c in cases]
    assert len(keys) == len(set(keys))
    for scene in ("sphere-20k", "sphere-1m", "objects-100"):
        vis = {c["visibility"] for c in cases if c["scene"] == scene and c["shading"] == "phong"}
        sh = {c["shading"] for c in cases if c["scene"] == scene and c["visibility"] == "zbuffer"}
        assert vis == set(VISIBILITY.names()) and sh == set(SHADING.names())
    shared = [c for c in cases if len(c["sections"]) > 1]
    assert shared and all(c["llvmpipe"] == (c["visibility"] == "zbuffer" and
                                            c["shading"] == "phong" and not c.get("probe"))
                          for c in cases)


def test_slope_is_the_log_log_exponent():
    x = np.array([1e4, 3e4, 1e5, 1e6])
    assert frame_time.slope(x, 5.0 * x ** 0.75) == pytest.approx(0.75)
    assert frame_time.slope([1], [2]) is None


@pytest.fixture(scope="module")
def child_result():
    case = frame_time._case("sphere-20k", size=48, rounds=1, section="methods")
    case["sections"] = [case.pop("section")]
    return dict(case, **frame_time.run_case(case, timeout=300))


def test_child_measures_a_case(child_result):
    r = child_result
    assert r["status"] == "ok", r
    assert r["faces"] == 20480 and r["covered"] > 0 and r["rounds"] == 1
    assert r["rss_peak_mb"] >= r["rss_import_mb"] > 0
    # the frame bytes are the buffers a 48x48 render holds: prim, depth, bary, image...
    assert r["frame_bytes"] == 48 * 48 * (4 + 4 + 8 + 12 + 4 + 4 + 4)
    assert r["mesh_bytes"] > r["faces"] * 12
    assert set(r["stages_ms"]) >= {"visibility", "shading", "composite"}
    assert ("llvmpipe_ms" in r) != ("llvmpipe_unavailable" in r)
    if "llvmpipe_ms" in r:  # the same scene: the same covered pixels, give or take edges
        assert abs(r["llvmpipe_covered"] - r["covered"]) <= 0.01 * r["covered"]


def test_report_tables_and_json(child_result, tmp_path):
    results = [json.loads(json.dumps(child_result))]
    frame_time.add_ratios(results)
    r = results[0]
    assert r["render_vs_zbuffer"] == 1.0 and r["visibility_vs_zbuffer"] == 1.0
    doc = {"cases": results, "memory_goal": 2.0, "scaling": frame_time.scaling(results)}
    out = io.StringIO()
    Printer(out).report(doc)
    text = out.getvalue()
    assert "Frame time per method: sphere-20k, 48x48" in text
    assert "Peak memory" in text
    assert ("render/llvmpipe" in text) or ("llvmpipe not available" in text)


def test_memory_probe_separates_the_runtime_from_the_render():
    cases = frame_time.plan_cases(False, 3, ("memory",))
    assert {(c["scene"], c["triangles"]) for c in cases} == {("sphere-1m", None),
                                                               ("uv-sphere", 1_002_000)}
    case = frame_time._case("sphere-20k", size=64, rounds=1, section="memory")
    case.update(probe="memory", llvmpipe=False, sections=[case.pop("section")])
    r = dict(case, **frame_time.run_case(case, timeout=300))
    assert r["status"] == "ok", r
    assert r["rss_runtime_mb"] > r["rss_import_mb"] > 0   # the tiny render loaded kernels
    assert 0 < r["shared_mb"] < r["rss_runtime_mb"]
    # the peak was reset to the runtime, then grew by at least the frame buffers' pages
    # that the render wrote (the geometry may come from the disk cache)
    assert r["render_peak_mb"] == pytest.approx(r["rss_peak_mb"] - r["rss_runtime_mb"])
    assert r["frame_bytes"] == 64 * 64 * (4 + 4 + 8 + 12 + 4 + 4 + 4)
    assert r["rss_peak_mb"] >= r["rss_runtime_mb"]
    frame_time.add_ratios([r])
    out = io.StringIO()
    Printer(out).report({"cases": [r], "memory_goal": 2.0})
    assert "Memory probe" in out.getvalue() and "the goal is for the 1M spheres" in out.getvalue()
