"""Ambient occlusion (``render.ambient_occlusion``): hemisphere rays against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

import renderlab
from renderlab.scene.build import build_geometry
from renderlab.shadows.rays import ambient_visibility
from renderlab.shadows.stage import Shadows
from renderlab.visibility.ray_casting.bvh import build_bvh
from tests.helpers import make_scene

H = 1.5  # the wall's height


def _wall_scene(**render):
    # a floor (y = 0) and a wall x = 0, H high and very long along z, facing +x
    wall = {"name": "wall", "shape": {"type": "polygons",
                                      "vertices": [[0, 0, -500], [0, 0, 500], [0, H, 500],
                                                   [0, H, -500]],
                                      "faces": [[0, 1, 2, 3]]}}
    floor = {"name": "floor", "shape": {"type": "plane", "size": [40, 40]}}
    return make_scene([floor, wall], {"m": {"ka": [1, 1, 1], "kd": [0, 0, 0]}},
                      [{"type": "ambient", "intensity": [1, 1, 1]}],
                      {"type": "perspective", "origin": [3, 3, 3], "target": [1, 0, 0]},
                      48, 36, render=render)


def _occlusion(geometry, pts, nrm, rays, distance=np.inf):
    b = build_bvh(geometry.vertices, geometry.faces)
    boxes = Shadows([], geometry, np.ones(len(geometry.faces)), None)._object_boxes()
    n = len(pts)
    out = np.empty(n)
    ambient_visibility(np.ascontiguousarray(pts), np.ascontiguousarray(nrm),
                       np.full(n, -1, np.int32), np.full(n, -1, np.int32), np.zeros(n, bool),
                       rays, distance, np.ascontiguousarray(geometry.vertices, np.float64),
                       np.ascontiguousarray(geometry.faces, np.int32),
                       np.zeros(len(geometry.faces)),
                       np.ascontiguousarray(geometry.face_object, np.int32), *boxes, b.lo,
                       b.hi, b.left, b.right, b.start, b.count, b.order, b.depth + 2, 1e-6, out)
    return out


def test_a_floor_beside_a_wall_sees_the_closed_form_share_of_the_sky():
    # a floor element at distance x from an infinitely long wall of height H: the wall's
    # form factor is (1 - x / sqrt(x^2 + H^2)) / 2, the rest of the hemisphere is sky
    geometry = build_geometry(_wall_scene())
    xs = np.array([0.1, 0.3, 0.7, 1.5, 3.0, 6.0])
    pts = np.repeat(np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)]), 400, axis=0)
    pts[:, 2] = np.tile(np.linspace(-5, 5, 400), len(xs))   # many points, many offsets
    nrm = np.tile([0.0, 1.0, 0.0], (len(pts), 1))
    got = _occlusion(geometry, pts, nrm, 64).reshape(len(xs), -1).mean(axis=1)
    want = 1.0 - 0.5 * (1.0 - xs / np.sqrt(xs ** 2 + H ** 2))
    # 25,600 rays per distance: the mean of independent rays would scatter by at most
    # sqrt(1/4 / 25600) = 3.1e-3; stratified, less. Rays uniform over the hemisphere
    # instead of cosine-weighted would be off by 0.01 to 0.1 here.
    np.testing.assert_allclose(got, want, atol=6e-3)


def test_distance_limits_what_hides_the_sky():
    geometry = build_geometry(_wall_scene())
    pts = np.array([[1.0, 0.0, 0.0]] * 200)
    pts[:, 2] = np.linspace(-3, 3, 200)
    nrm = np.tile([0.0, 1.0, 0.0], (200, 1))
    assert (_occlusion(geometry, pts, nrm, 64, distance=0.99) == 1.0).all()  # wall beyond
    assert _occlusion(geometry, pts, nrm, 64, distance=50.0).mean() < 0.9


def test_a_render_darkens_the_ambient_term_by_the_occlusion_only():
    plain = renderlab.render(_wall_scene())
    ao = renderlab.render(_wall_scene(ambient_occlusion={"rays": 32}))
    floor = plain.object_id == 0
    ratio = ao.image[..., 0][floor] / plain.image[..., 0][floor]
    assert ratio.min() > 0.45 and ratio.max() <= 1.0 and ratio.min() < 0.8
    step = next(s for s in ao.plan.steps if s.stage == "shadows")
    assert step.ran and "32 hemisphere ray(s)" in step.why
    assert ao.stats["shadows"]["ambient"]["rays"] == 32 * ao.stats["shadows"]["ambient"][
        "samples_tested"]


def test_ambient_occlusion_matches_the_textbook_reference(tmp_path):
    from renderlab.reference.cache import load_reference, make_reference

    scene = _wall_scene(ambient_occlusion={"rays": 64}, samples=4)
    scene = scene.model_copy(update={"reference": scene.reference.model_copy(
        update={"spp": 256})})
    result = renderlab.render(scene)
    ref = load_reference(make_reference(scene, result.geometry, tmp_path).path)
    inner = np.zeros(result.image.shape[:2], bool)
    inner[4:-4, 4:-4] = True
    err = np.abs(result.image - ref.rgb).max(axis=2)[inner]
    # both Monte Carlo over the hemisphere: agreement to their noise (the reference's
    # 256 one-ray samples a pixel: ~0.03 per pixel at worst), and unbiased on the whole
    assert np.median(err) < 0.03
    assert abs(result.image[inner].mean() - ref.rgb[inner].mean()) < 3e-3


@pytest.mark.parametrize("ao, where", [({"rays": 0}, "render.ambient_occlusion.rays"),
                                       ({"distance": -1}, "render.ambient_occlusion.distance")])
def test_bad_ambient_occlusion_names_the_place(ao, where):
    from renderlab.config.loader import SceneError, scene_from_dict

    with pytest.raises(SceneError) as err:
        scene_from_dict({"image": {"width": 8, "height": 6},
                         "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
                         "materials": {"m": {}},
                         "objects": [{"shape": {"type": "sphere"}, "material": "m"}],
                         "render": {"ambient_occlusion": ao}})
    assert where in str(err.value) and len(str(err.value).splitlines()) == 1
