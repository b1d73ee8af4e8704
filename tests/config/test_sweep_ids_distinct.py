"""Sweep point ids stay distinct when values clean to the same text: each point has its
own folder, the ids stay readable (the cleaned value leads) and are the same on every
expansion."""

from __future__ import annotations

import pytest

from renderlab.config.sweep import point_id, sweep_points

BASE = {"image": {"width": 8, "height": 6}, "camera": {"origin": [0, 0, 3],
                                                       "target": [0, 0, 0]},
        "materials": {"m": {"kd": 0.5}}, "objects": [], "lights": []}


@pytest.mark.parametrize("values", [
    ["a/b", "a b", "a:b", "a-b", "a?b", "a\\b"],
    ["x..y", "x.y", "x...y"],
    [1, "1", 1.0, True, "true"],
    [[1, 2], "1_2", [1, [2]]],
])
def test_values_that_clean_alike_get_distinct_ids(values):
    points = sweep_points(dict(BASE, name="s"), [("objects_note", values)])
    ids = [p.point_id for p in points]
    assert len(ids) == len(set(ids)) == len(points)
    for pid in ids:
        assert "/" not in pid and ".." not in pid and pid.strip(".") == pid
    again = [p.point_id for p in sweep_points(dict(BASE, name="s"),
                                              [("objects_note", values)])]
    assert again == ids


def test_a_cleaned_id_stays_readable():
    pid = point_id(["label"], [("render.label", "a/b")])
    assert pid.startswith("label=a-b-") and len(pid) == len("label=a-b-") + 8
    assert point_id(["label"], [("render.label", "ab")]) == "label=ab"


def test_a_real_sweep_writes_one_folder_per_value(tmp_path):
    from renderlab.sweep import run_sweep
    from tests.helpers import ROOT

    names = ["a/b", "a b", "a:b"]
    summary = run_sweep(ROOT / "configs" / "spheres-shading.yaml",
                        ["image.width=16", "image.height=12",
                         f"objects[0].name={','.join(names)}"], tmp_path / "out")
    assert summary["failed"] == 0
    folders = {p["out"] for p in summary["points"]}
    assert len(folders) == 3
    for p in summary["points"]:
        assert (tmp_path / "out" / p["id"] / "run.json").is_file()
    assert sorted(x.name for x in (tmp_path / "out").iterdir() if x.is_dir()) == sorted(
        p["id"] for p in summary["points"])


def test_two_axes_whose_joined_text_agrees_stay_apart():
    a = point_id(["p", "q"], [("x.p", "1,q=2"), ("x.q", "3")])
    b = point_id(["p", "q"], [("x.p", "1"), ("x.q", "2,q=3")])
    assert a != b
