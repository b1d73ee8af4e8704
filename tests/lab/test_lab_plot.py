"""The lab's plot data (``renderlab.lab.plot``) on points made here: one plot per scene, the
points of interleaved scenes never mixed, methods in the order first rendered, and a
point's time the warm median of its timing, never its first (cold) call."""

from __future__ import annotations

from types import SimpleNamespace

from renderlab.lab.plot import LAB_REPEAT, make_point, plot_json
from renderlab.timing import RenderTiming, Spread


def _plan(visibility, *shading):
    return SimpleNamespace(visibility_run=visibility, shading_methods=list(shading))


def _timing(first, *warm):
    return RenderTiming(Spread(tuple(warm)), {}, first)


def test_a_point_is_the_warm_median_and_keeps_the_cold_call_apart():
    # a cold first call far slower than every warm one: it must not leak into the figure
    p = make_point(1, "a.yaml", _plan("zbuffer", "phong"), _timing(9.0, 0.03, 0.01, 0.02),
                   0.05, ["render.visibility=zbuffer", "materials.m.kd=[1, 0, 0]", "sweep=null"])
    assert (p["seconds"], p["min_seconds"], p["max_seconds"], p["n"]) == (0.02, 0.01, 0.03, 3)
    assert p["timing"]["first_s"] == 9.0 and 9.0 not in p["timing"]["render"]["samples_s"]
    assert p["method"] == "zbuffer + phong"
    assert p["choices"] == ["materials.m.kd=[1, 0, 0]"]        # not the method, not sweep=null


def test_two_scenes_make_two_plots_and_never_mix():
    made = [("a.yaml", "zbuffer", 0.1), ("b.yaml", "zbuffer", 0.2), ("a.yaml", "scanline", 0.3),
            ("a.yaml", "zbuffer", None), ("b.yaml", "abuffer", 0.4)]
    points = [make_point(k, scene, _plan(vis, "flat"), _timing(1.0, 0.01 * k), rmse, [])
              for k, (scene, vis, rmse) in enumerate(made, start=1)]
    plot = plot_json(reversed(points))                     # job order, whatever the input's
    assert plot["repeat"] == LAB_REPEAT
    assert [g["scene"] for g in plot["scenes"]] == ["a.yaml", "b.yaml"]
    a, b = plot["scenes"]
    assert [(m["method"], [p["job"] for p in m["points"]]) for m in a["methods"]] == [
        ("zbuffer + flat", [1, 4]), ("scanline + flat", [3])]
    assert [(m["method"], [p["job"] for p in m["points"]]) for m in b["methods"]] == [
        ("zbuffer + flat", [2]), ("abuffer + flat", [5])]
    for group in plot["scenes"]:
        assert {p["scene"] for m in group["methods"] for p in m["points"]} == {group["scene"]}
    assert (a["plotted"], a["unplotted"], b["plotted"], b["unplotted"]) == (2, 1, 2, 0)
