"""kind: direct (Mitsuba's path tracer stopped at depth 2): the textbook model with shadow
rays where the material is diffuse, no indirect light, and the emissive surfaces the camera
sees at renderlab's values."""

import numpy as np
import pytest

import renderlab
from renderlab.config import scene_from_dict
from renderlab.errors import RenderlabError, SceneError
from renderlab.reference.render import render_job
from renderlab.scene.build import build_geometry

from tests.helpers import make_scene, textbook, tol

#: Diffuse only: the course's kd (N.L) and Mitsuba's diffuse rho / pi agree once the light
#: carries pi (docs/design.md, "The ground truth: Mitsuba 3"); no ambient, which the path
#: tracer has not.
DIFFUSE = {"kd": [0.6, 0.5, 0.4], "ka": 0.0, "ks": 0.0}
LIGHT = {"type": "point", "position": [1.5, 3.0, 0.5], "intensity": [4.0, 3.5, 3.0]}
SPHERE_C, SPHERE_R = np.array([0.0, 0.7, 0.0]), 0.7


def _scene(objects, materials, lights, camera, width, height, **extra):
    scene = make_scene(objects, materials, lights, camera, width, height, **extra)
    return scene, build_geometry(scene, scene.base_dir)


def _segment_distance(p, a, c):
    """(n,) distance from c (3,) to the segments p (n, 3) -> a (3,)."""
    d = a - p
    t = np.clip(np.sum((c - p) * d, -1) / np.sum(d * d, -1), 0.0, 1.0)
    return np.linalg.norm(p + t[:, None] * d - c, axis=-1)


def test_direct_matches_the_textbook_shadow_rays():
    """A sphere on a plane under one point light: kind direct and the textbook integrator
    with render.shadows: ray give the same pixels, the closed form where the light is
    certainly seen and 0 where the sphere certainly hides it."""
    scene, geo = _scene(
        [{"shape": {"type": "plane", "size": [6, 6]}},
         {"shape": {"type": "sphere", "subdivisions": 3}, "smooth": True,
          "transform": {"scale": [SPHERE_R] * 3, "translate": SPHERE_C.tolist()}}],
        {"m": DIFFUSE}, [LIGHT],
        {"type": "perspective", "origin": [-2.0, 3.5, 3.5], "target": [0.3, 0.0, -0.3],
         "fov": 55}, 48, 36, render={"shadows": "ray"})
    # one point light: the path tracer's one light sample per hit is exact at 1 spp
    direct, info = render_job(scene, geo, kind="direct", pixel_centres=True)
    book, _ = render_job(scene, geo, kind="textbook", pixel_centres=True, aovs=False)
    assert info["max_depth"] == 2
    keep = (direct["object_id"] >= 0) & ~direct["terminator"]
    np.testing.assert_allclose(direct["rgb"][keep], book["rgb"][keep],
                               rtol=tol.f32_arith, atol=tol.f32)

    plane = direct["object_id"] == 0
    p = direct["position"][plane].astype(np.float64)
    closed = textbook(p, (0, 1, 0), scene.camera.origin, DIFFUSE["kd"], (0, 0, 0), 1.0,
                      [LIGHT])
    gap = _segment_distance(p, np.asarray(LIGHT["position"]), SPHERE_C)
    # the icosphere lies between 0.99 r and r: margins either side of its outline
    hidden, seen = gap < 0.95 * SPHERE_R, gap > 1.02 * SPHERE_R
    got = direct["rgb"][plane].astype(np.float64)
    assert hidden.sum() > 30 and seen.sum() > 300
    assert closed[hidden].min() > 0.02  # the light faces them: only the shadow darkens
    np.testing.assert_array_equal(got[hidden], 0.0)
    np.testing.assert_allclose(got[seen], closed[seen], rtol=tol.f32_arith, atol=tol.f32)


def test_direct_leaves_out_the_light_between_facing_walls():
    """Two walls facing each other across a point light: kind physical (depth 8) brightens
    each wall with the other's light; kind direct stays at the direct closed form."""
    wall = {"kd": 0.8, "ka": 0.0, "ks": 0.0}
    light = {"type": "point", "position": [0.0, 0.0, 0.0], "intensity": [2.0, 2.0, 2.0]}
    scene, geo = _scene(
        [{"shape": {"type": "plane", "size": [2, 2]},
          "transform": {"rotate": [{"axis": [0, 0, 1], "angle": -90}], "translate": [-1, 0, 0]}},
         {"shape": {"type": "plane", "size": [2, 2]},
          "transform": {"rotate": [{"axis": [0, 0, 1], "angle": 90}], "translate": [1, 0, 0]}}],
        {"w": wall}, [light],
        {"type": "perspective", "origin": [0.0, 0.3, 3.0], "target": [0.0, 0.0, 0.0],
         "fov": 60}, 40, 30, reference={"spp": 64})
    direct, _ = render_job(scene, geo, kind="direct", pixel_centres=True)
    physical, info = render_job(scene, geo, kind="physical", aovs=False)
    assert info["max_depth"] == 8
    on = direct["object_id"] >= 0
    p, n = direct["position"][on].astype(np.float64), direct["geo_normal"][on]
    closed = textbook(p, n, scene.camera.origin, [0.8] * 3, (0, 0, 0), 1.0, [light])
    assert on.sum() > 200
    np.testing.assert_allclose(direct["rgb"][on], closed, rtol=tol.f32_arith, atol=tol.f32)
    inside = on & (physical["alpha"] == 1.0)  # away from the walls' outlines
    extra = (physical["rgb"] - direct["rgb"])[inside]
    se = float(np.sqrt(np.sum(physical["stderr"][inside] ** 2)) / extra.size)  # of the mean
    assert extra.mean() > 20 * se, (extra.mean(), se)
    assert extra.mean() > 0.1 * direct["rgb"][inside].mean()


@pytest.mark.parametrize("kind", ["direct", "physical"])
def test_emissive_quad_seen_head_on_matches_renderlab(kind):
    """An emissive quad and no light: the reference sees renderlab's emission (radiance
    e, not pi e: no BSDF lies between an emitter and the camera), the background around."""
    glow, bg = [0.7, 0.4, 0.2], [0.05, 0.05, 0.1]
    scene, geo = _scene([{"shape": {"type": "plane", "size": [2, 2]}}],
                        {"lamp": {"kd": 0.5, "ka": 0.0, "emission": glow}}, [],
                        {"type": "perspective", "origin": [0, 4, 0.01], "target": [0, 0, 0],
                         "fov": 40}, 24, 18, image={"width": 24, "height": 18,
                                                    "background": bg},
                        reference={"kind": kind, "spp": 4})
    ours = renderlab.render(scene).image.astype(np.float64)
    ref, _ = render_job(scene, geo, aovs=False)
    full, empty = ref["alpha"] == 1.0, ref["alpha"] == 0.0
    assert full.sum() > 40 and empty.sum() > 40
    np.testing.assert_allclose(ref["rgb"][full], ours[full], rtol=tol.f32_arith)
    np.testing.assert_allclose(ours[full], np.broadcast_to(glow, ours[full].shape),
                               rtol=tol.f32)
    np.testing.assert_allclose(ref["rgb"][empty], np.broadcast_to(bg, ref["rgb"][empty].shape),
                               rtol=tol.f32)


def _dict(reference, **extra):
    return {"name": "t", "image": {"width": 8, "height": 6},
            "camera": {"type": "perspective", "origin": [0, 0, 5], "target": [0, 0, 0]},
            "materials": {"m": {}}, "objects": [{"shape": {"type": "sphere"}, "material": "m"}],
            "reference": reference, **extra}


def test_direct_refuses_a_max_depth():
    with pytest.raises(SceneError) as info:
        scene_from_dict(_dict({"kind": "direct", "max_depth": 3}))
    assert str(info.value).startswith("reference.max_depth: kind direct always traces depth 2")
    assert "\n" not in str(info.value)
    assert scene_from_dict(_dict({"kind": "physical", "max_depth": 3})).reference.max_depth == 3


@pytest.mark.parametrize("material, light, where", [
    ({"opacity": 0.5}, {"type": "point", "position": [0, 2, 2], "intensity": 1.0},
     "materials.m.opacity: reference.kind direct"),
    ({"emission": 1.0}, {"type": "area", "center": [0, 2, 0], "u": [1, 0, 0],
                         "v": [0, 0, 1], "radiance": 1.0},
     "lights[0]: reference.kind direct shows emissive materials (m)"),
], ids=["see-through", "emission-beside-area-light"])
def test_direct_refuses_what_it_cannot_render_like_renderlab(material, light, where):
    scene = scene_from_dict(_dict({"kind": "direct"}, materials={"m": material},
                                  lights=[light]))
    with pytest.raises(RenderlabError) as info:
        render_job(scene, build_geometry(scene, scene.base_dir))
    assert str(info.value).startswith(where)
