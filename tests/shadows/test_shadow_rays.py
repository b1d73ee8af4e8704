"""Shadow rays (``render.shadows: ray``): the kernel against closed forms and its reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

import renderlab
from renderlab.scene.build import build_geometry
from renderlab.scene.lights import light_table
from renderlab.shading.illumination import pack_lights
from renderlab.shadows.rays import group_visibility
from renderlab.shadows.reference import group_visibility_reference
from renderlab.visibility.ray_casting.bvh import build_bvh
from tests.helpers import make_scene

# A ball of radius R centred C above the floor y = 0, a point light at height H above the
# ball's centre: the umbra on the floor is the disc of radius H tan(asin(R / (H - C))).
R, C, H = 0.8, 1.2, 5.0
UMBRA = H * math.tan(math.asin(R / (H - C)))


def _ball_scene(lights, shadows="ray", subdivisions=4, **render):
    return make_scene(
        [{"name": "floor", "shape": {"type": "plane", "size": [12, 12]}},
         {"name": "ball", "shape": {"type": "sphere", "subdivisions": subdivisions},
          "smooth": True, "transform": {"scale": R, "translate": [0, C, 0]}}],
        {"m": {"ka": [0.2, 0.2, 0.2], "kd": [0.7, 0.7, 0.7], "ks": [0.3, 0.3, 0.3],
               "shininess": 10}},
        lights, {"type": "perspective", "origin": [0, 7, 7], "target": [0, 0, 0], "fov": 45},
        64, 48, render={"shadows": shadows, **render})


def _visibility(geometry, lights, pts, nrm, own=None, opacity=None, own_obj=None, safe=None,
                snrm=None):
    from renderlab.shadows.stage import Shadows

    b = build_bvh(geometry.vertices, geometry.faces)
    _, points, dirs, _ = pack_lights(light_table(lights))
    nf, n = len(geometry.faces), len(pts)
    passes = np.zeros(nf) if opacity is None else 1.0 - np.asarray(opacity, np.float64)
    own = np.full(n, -1, np.int32) if own is None else own
    own_obj = np.full(n, -1, np.int32) if own_obj is None else own_obj
    safe = np.zeros(n, np.bool_) if safe is None else safe
    boxes = Shadows([], geometry, np.ones(nf), None)._object_boxes()
    out = np.empty(n)
    snrm = nrm if snrm is None else snrm
    group_visibility(np.ascontiguousarray(pts, np.float64), np.ascontiguousarray(nrm, np.float64),
                     np.ascontiguousarray(snrm, np.float64), own, own_obj, safe, points, dirs,
                     np.ascontiguousarray(geometry.vertices, np.float64),
                     np.ascontiguousarray(geometry.faces, np.int32), passes,
                     np.ascontiguousarray(geometry.face_object, np.int32), *boxes, b.lo, b.hi,
                     b.left, b.right, b.start, b.count, b.order, b.depth + 2, 1e-6, out)
    return out


def _floor_points(radii, angles):
    rr, aa = np.meshgrid(radii, angles)
    pts = np.stack([rr.ravel() * np.cos(aa.ravel()), np.zeros(rr.size),
                    rr.ravel() * np.sin(aa.ravel())], axis=1)
    return pts, np.tile([0.0, 1.0, 0.0], (len(pts), 1)), rr.ravel()


def test_hard_shadow_of_a_ball_is_the_closed_form_umbra_disc():
    light = {"type": "point", "position": [0, H, 0], "intensity": [9, 9, 9]}
    scene = _ball_scene([light])
    geometry = build_geometry(scene)
    radii = np.linspace(0.0, 2.0 * UMBRA, 81)
    pts, nrm, r = _floor_points(radii, np.linspace(0, 2 * np.pi, 24, endpoint=False))
    vis = _visibility(geometry, scene.lights, pts, nrm)
    assert set(np.unique(vis)) <= {0.0, 1.0}          # a point light: all or nothing
    # the tessellated ball lies inside the sphere, its vertices on it: the shadow's edge
    # falls within a few per cent inside the true umbra's
    assert (vis[r < 0.95 * UMBRA] == 0.0).all()
    assert (vis[r > 1.01 * UMBRA] == 1.0).all()


def test_a_point_outside_the_umbra_is_lit_exactly_as_without_shadows():
    light = {"type": "point", "position": [0.5, H, 0.3], "intensity": [9, 9, 9]}
    for shading in ("flat", "gouraud", "phong", "fast_phong"):
        lit = renderlab.render(_ball_scene([{"type": "ambient", "intensity": [1, 1, 1]}, light],
                                           shading=shading))
        plain = renderlab.render(_ball_scene([{"type": "ambient", "intensity": [1, 1, 1]},
                                              light], shadows="none", shading=shading))
        ambient = renderlab.render(_ball_scene([{"type": "ambient", "intensity": [1, 1, 1]}],
                                               shadows="none", shading=shading))
        shadowed = (lit.image != plain.image).any(axis=2)
        assert 0 < shadowed.sum() < 0.5 * shadowed.size, shading
        # outside the shadow, bit for bit the unshadowed picture
        np.testing.assert_array_equal(lit.image[~shadowed], plain.image[~shadowed])
        # one sample per pixel and one point light: a pixel is lit or in the umbra, where
        # only the ambient term is left
        np.testing.assert_allclose(lit.image[shadowed], ambient.image[shadowed], rtol=1e-6,
                                   atol=1e-6, err_msg=shading)


def test_the_kernel_equals_the_face_by_face_reference():
    rng = np.random.default_rng(7)
    scene = _ball_scene([{"type": "point", "position": [1.5, 4.0, -0.5], "intensity": [3, 2, 1]},
                         {"type": "directional", "direction": [0.3, -1, 0.2],
                          "intensity": [1, 1, 1]},
                         {"type": "area", "center": [-1, 4, 1], "u": [1, 0, 0], "v": [0, 0, 1],
                          "radiance": [1, 1, 1], "samples": 9}], subdivisions=2)
    geometry = build_geometry(scene)
    pts = np.column_stack([rng.uniform(-3, 3, 400), rng.uniform(0, 2.5, 400),
                           rng.uniform(-3, 3, 400)])
    nrm = rng.normal(size=(400, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    own = rng.integers(-1, len(geometry.faces), 400).astype(np.int32)
    own_obj = rng.integers(0, 2, 400).astype(np.int32)
    safe = rng.random(400) < 0.5
    opacity = rng.choice([1.0, 0.5, 0.25], len(geometry.faces))
    snrm = nrm + 0.4 * rng.normal(size=(400, 3))      # shading normals tilted off the faces'
    snrm /= np.linalg.norm(snrm, axis=1, keepdims=True)
    for light in scene.lights:
        got = _visibility(geometry, [light], pts, nrm, own, opacity, own_obj, safe, snrm)
        want = group_visibility_reference(pts, nrm, own, light_table([light]),
                                          geometry.vertices, geometry.faces, opacity, 1e-6,
                                          own_obj, safe, geometry.face_object, snrm)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        assert 0.0 < got.mean() < 1.0  # some points shadowed, some lit: the test can fail


def test_soft_shadow_of_a_disc_is_the_visible_fraction_of_the_sub_lights():
    # a square light (n x n sub-lights) at height 4 over a floor point, a horizontal
    # regular 64-gon of radius 0.5 at height 2 between: a sub-light is hidden exactly when
    # the segment from the point to it crosses the polygon
    n, sides, rad, hd, hl = 8, 64, 0.5, 2.0, 4.0
    ang = np.arange(sides) * 2 * np.pi / sides
    disc_v = np.column_stack([rad * np.cos(ang), np.full(sides, hd), rad * np.sin(ang)])
    scene = make_scene([{"shape": {"type": "polygons", "vertices": disc_v.tolist(),
                                   "faces": [list(range(sides))]}}],
                       lights=[{"type": "area", "center": [0, hl, 0], "u": [1, 0, 0],
                                "v": [0, 0, 1], "radiance": [1, 1, 1], "samples": n * n}])
    geometry = build_geometry(scene)
    table = light_table(scene.lights)
    xs = np.linspace(-1.5, 1.5, 41)
    pts = np.column_stack([xs, np.zeros_like(xs), 0.13 * xs])
    nrm = np.tile([0.0, 1.0, 0.0], (len(xs), 1))
    got = _visibility(geometry, scene.lights, pts, nrm)
    want = np.empty(len(xs))
    apothem = rad * math.cos(math.pi / sides)
    for i, p in enumerate(pts):
        to = table.point_position - p
        d = np.linalg.norm(to, axis=1)
        cos_r = to[:, 1] / d                      # floor normal +y
        cos_e = to[:, 1] / d                      # the light faces -y
        w = cos_r * cos_e / d ** 2
        hit = p + to * ((hd - p[1]) / to[:, 1])[:, None]   # where each segment meets y = hd
        a = np.arctan2(hit[:, 2], hit[:, 0]) % (2 * np.pi / sides) - math.pi / sides
        inside = np.hypot(hit[:, 0], hit[:, 2]) * np.cos(a) <= apothem
        want[i] = (w * ~inside).sum() / w.sum()
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert want.min() == 0.0 and want.max() == 1.0 and ((want > 0) & (want < 1)).sum() >= 6


@pytest.mark.parametrize("visibility", ["zbuffer", "abuffer", "ray_casting"])
def test_every_visibility_method_casts_the_same_shadow(visibility):
    light = {"type": "point", "position": [0.5, H, 0.3], "intensity": [9, 9, 9]}
    lights = [{"type": "ambient", "intensity": [1, 1, 1]}, light]
    want = renderlab.render(_ball_scene(lights, samples=4))
    got = renderlab.render(_ball_scene(lights, samples=4, visibility=visibility))
    np.testing.assert_allclose(got.image, want.image, rtol=1e-6, atol=1e-6)


def test_the_plan_skips_a_lone_plane_and_says_why():
    scene = make_scene([{"shape": {"type": "plane", "size": [4, 4]}}],
                       lights=[{"type": "point", "position": [0, 3, 3], "intensity": [5, 5, 5]},
                               {"type": "point", "position": [0, 3, 0], "intensity": 0}],
                       camera={"origin": [0, 5, 5], "target": [0, 0, 0]},
                       render={"shadows": "ray"})
    result = renderlab.render(scene)
    step = next(s for s in result.plan.steps if s.stage == "shadows")
    assert not step.ran and "plane" in step.why and "lights[0]" in step.why
    assert "lights[1]: " in step.why and "intensity" in step.why  # the light's own reason
    assert "shadows" not in result.stats
    plain = renderlab.render(scene.model_copy(update={"render": scene.render.model_copy(
        update={"shadows": "none"})}))
    np.testing.assert_array_equal(result.image, plain.image)


def test_a_lone_convex_object_seen_from_inside_shadows_itself():
    # the eye inside a big sphere, the light outside: the wall the eye sees faces the
    # light's side of its own plane from within, and the sphere's far side hides it
    lights = [{"type": "ambient", "intensity": 0.1},
              {"type": "point", "position": [-6, 0, 0], "intensity": [30, 30, 30]}]
    scene = make_scene([{"shape": {"type": "sphere", "subdivisions": 3},
                         "transform": {"scale": 3}}], {"m": {"ka": 1, "kd": 0.7}}, lights,
                       {"origin": [0, 0, 0], "target": [1, 0, 0], "near": 0.1, "far": 10},
                       render={"shadows": "ray"})
    lit = renderlab.render(scene)
    ambient = renderlab.render(scene.model_copy(update={"lights": scene.lights[:1]}))
    np.testing.assert_allclose(lit.image, ambient.image, rtol=1e-6, atol=1e-6)


def test_a_light_of_its_own_overrides_render_shadows():
    lights = [{"type": "point", "position": [0.5, H, 0.3], "intensity": [9, 9, 9],
               "shadows": "none"}]
    r = renderlab.render(_ball_scene(lights))
    step = next(s for s in r.plan.steps if s.stage == "shadows")
    assert not step.ran and "shadows" not in r.stats
    lights[0]["shadows"] = "ray"
    r = renderlab.render(_ball_scene(lights, shadows="none"))
    assert r.stats["shadows"]["lights[0]"]["samples_shadowed"] > 0


@pytest.mark.parametrize("render, lights, where, fix", [
    ({"shadows": True}, [], "render.shadows", "shadow_map"),
    ({"shadows": "ray", "visibility": "backface_only"}, [], "render.shadows",
     "pick another render.visibility"),
    ({"visibility": "backface_only"},
     [{"type": "point", "position": [0, 3, 0], "intensity": 1, "shadows": "shadow_map"}],
     "lights[0].shadows", "pick another render.visibility"),
    ({"shadows": "soft"}, [], "render.shadows", "'ray'"),
    ({"shadow_map": {"size": 4}}, [], "render.shadow_map.size", "16"),
])
def test_bad_shadow_settings_name_the_place_and_the_fix(render, lights, where, fix):
    from renderlab.config.loader import SceneError, scene_from_dict

    with pytest.raises(SceneError) as err:
        scene_from_dict({"image": {"width": 8, "height": 6},
                         "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
                         "materials": {"m": {}}, "objects": [{"shape": {"type": "sphere"},
                                                              "material": "m"}],
                         "lights": lights, "render": render})
    text = str(err.value)
    assert where in text and fix in text and len(text.splitlines()) == 1


def test_a_smooth_normal_past_the_terminator_is_shadowed_by_its_own_body():
    # a closed cylinder (caps on) under a light just above its top: a point on the side
    # near the top faces away from the light (face normal horizontal), but its smooth
    # normal tilts up towards it; the ray to the light crosses the top cap, so the
    # cylinder's own body hides the light, as it does in the reference's ray test
    scene = make_scene([{"name": "post", "shape": {"type": "cylinder", "segments": 32},
                         "smooth": True, "transform": {"scale": [0.05, 0.6, 0.05],
                                                       "translate": [0, 0.6, 0]}}],
                       lights=[{"type": "point", "position": [0, 1.3, 0], "intensity": 1}])
    geometry = build_geometry(scene)
    pts = np.array([[0.05, 1.15, 0.0], [0.0, 1.18, 0.05]])
    nrm = np.array([[1.0, 0, 0], [0, 0, 1.0]])
    snrm = np.array([[0.6, 0.8, 0], [0, 0.8, 0.6]])
    obj = np.zeros(2, np.int32)
    safe = np.ones(2, bool)                      # closed and convex, seen from outside
    assert (_visibility(geometry, scene.lights, pts, nrm, None, None, obj, safe, snrm) == 0).all()
    # with the light beside the post instead, the same points are lit
    beside = [scene.lights[0].model_copy(update={"position": (2.0, 1.2, 2.0)})]
    assert (_visibility(geometry, beside, pts, nrm, None, None, obj, safe, snrm) == 1).all()


def test_many_objects_skip_the_boxes_and_agree_with_the_reference():
    from renderlab.shadows.rays import MAX_BOXES

    rng = np.random.default_rng(3)
    cubes = [{"shape": {"type": "cube"},
              "transform": {"scale": 0.15, "translate": rng.uniform(-2, 2, 3).tolist()}}
             for _ in range(MAX_BOXES + 8)]
    scene = make_scene(cubes, lights=[{"type": "point", "position": [0.3, 4, 0.2],
                                       "intensity": 1}])
    geometry = build_geometry(scene)
    pts = rng.uniform(-2.5, 2.5, (300, 3))
    nrm = np.tile([0.0, 1.0, 0.0], (300, 1))
    got = _visibility(geometry, scene.lights, pts, nrm)
    want = group_visibility_reference(pts, nrm, np.full(300, -1), light_table(scene.lights),
                                      geometry.vertices, geometry.faces,
                                      np.ones(len(geometry.faces)), 1e-6)
    np.testing.assert_array_equal(got, want)
    assert 0.0 < got.mean() < 1.0
