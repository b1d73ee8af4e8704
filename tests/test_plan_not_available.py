"""The plan: fields whose method has not landed stop with "not available yet: FIELD"."""

import pytest

from renderlab.config.loader import scene_from_dict
from renderlab.errors import NotAvailableYet, RenderlabError
from renderlab.plan import make_plan

BASE = {
    "image": {"width": 8, "height": 8},
    "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
    "materials": {"m": {"kd": 0.5}},
    "objects": [{"shape": {"type": "cube"}, "material": "m"}],
    "lights": [{"type": "ambient", "intensity": 0.1}],
}


def _with(path, value):
    data = {k: (dict(v) if isinstance(v, dict) else list(v)) for k, v in BASE.items()}
    head, _, key = path.partition(".")
    if key:
        data.setdefault(head, {})
        data[head] = dict(data[head], **{key: value})
    else:
        data[head] = value
    return scene_from_dict(data)


def test_not_available_yet(monkeypatch):
    """A name the registry plans but has no method for validates, then the plan stops it."""
    from renderlab.registry import SHADING

    monkeypatch.setitem(SHADING.planned, "toon", "cel shading")
    scene = _with("render", {"shading": "toon"})
    with pytest.raises(NotAvailableYet) as exc:
        make_plan(scene)
    assert str(exc.value).startswith("not available yet: render.shading: toon")


def test_a_sweep_is_rendered_point_by_point():
    """A scene with a sweep is many renders: its plan says to run ``renderlab sweep``; each
    point (the sweep's overrides, ``sweep`` cleared) plans as an ordinary scene."""
    from renderlab.config.sweep import sweep_points

    scene = _with("sweep", {"render.shading": ["flat", "phong"]})
    with pytest.raises(RenderlabError, match=r"sweep: .*renderlab sweep") as exc:
        make_plan(scene)
    assert not isinstance(exc.value, NotAvailableYet)
    for point in sweep_points(scene):
        data = {k: (dict(v) if isinstance(v, dict) else list(v)) for k, v in BASE.items()}
        plan = make_plan(scene_from_dict(dict(data, sweep=scene.sweep),
                                         overrides=point.overrides))
        assert plan.shading == dict(point.choices)["render.shading"]


def test_available_scene_plans_and_explains_skips():
    plan = make_plan(scene_from_dict(BASE))
    steps = {s.stage: s for s in plan.steps}
    assert steps["direct"].ran is False and "no point or directional" in steps["direct"].why
    assert steps["specular"].ran is False
    assert steps["backface"].ran and "auto" in steps["backface"].why
    assert plan.visibility == "zbuffer" and plan.shading_methods == ("phong",)


def test_transparency_needs_the_abuffer():
    data = dict(BASE, materials={"m": {"kd": 0.5, "opacity": 0.5}})
    with pytest.raises(RenderlabError, match="materials.m.opacity.*render.visibility: abuffer"):
        make_plan(scene_from_dict(data))
    plan = make_plan(scene_from_dict(dict(data, render={"visibility": "abuffer"})))
    assert "transparent" in {s.stage: s for s in plan.steps}["visibility"].why


def test_abuffer_plan_says_it_reduces_to_the_depth_buffer():
    plan = make_plan(scene_from_dict(dict(BASE, render={"visibility": "abuffer"})))
    assert "reduces to the depth buffer" in {s.stage: s for s in plan.steps}["visibility"].why


def test_auto_culling_spares_a_closed_mesh_with_the_eye_inside():
    import numpy as np

    from renderlab.culling import cull_objects
    from renderlab.scene.build import build_geometry

    data = dict(BASE, objects=[
        {"name": "room", "shape": {"type": "cube"}, "material": "m",
         "transform": {"scale": 10}},
        {"name": "box", "shape": {"type": "cube"}, "material": "m"},
        {"name": "floor", "shape": {"type": "plane"}, "material": "m",
         "transform": {"translate": [0, -2, 0]}}])
    geo = build_geometry(scene_from_dict(data))
    eye = np.array([0.0, 0.0, 5.0])  # inside the room, outside the box
    assert cull_objects(geo, eye, "auto").tolist() == [False, True, False]
    hand_built = type(geo)(**{**geo.__dict__, "object_bounds": None})
    assert cull_objects(hand_built, eye, "auto").tolist() == [False, True, False]
    assert cull_objects(geo, eye, "on").all() and not cull_objects(geo, eye, "off").any()
