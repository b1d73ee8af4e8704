"""Area lights (Monte Carlo), the standard-error estimate, transparency and background."""

import numpy as np
import pytest

from renderlab.reference.render import batch_plan, render_job
from renderlab.scene.camera import camera_from_config

from tests.helpers import (make_geometry, make_scene, plane_hits, plane_scene, polygon_object, quad)

KD = (0.6, 0.5, 0.4)
AREA = {"type": "area", "center": [0.2, 1.2, 0.0], "u": [0.8, 0.0, 0.0], "v": [0.0, 0.0, 0.6],
        "radiance": [2.0, 2.0, 2.0]}


def _area_closed_form(p, n=96):
    """kd * sum over an n x n grid of cosine sub-lights (the course's distributed source)."""
    c, u, v = (np.asarray(AREA[k], float) for k in ("center", "u", "v"))
    normal = np.cross(u, v)
    area = np.linalg.norm(normal)
    normal /= area
    g = (np.arange(n) + 0.5) / n - 0.5
    out = np.zeros(p.shape[:-1])
    for a in g:
        for b in g:
            lv = c + a * u + b * v - p
            d2 = np.sum(lv * lv, -1)
            l = lv / np.sqrt(d2)[..., None]
            cos_l = np.maximum(-(l @ normal), 0)
            out += cos_l * np.maximum(l[..., 1], 0) / d2
    return np.asarray(KD) * (AREA["radiance"][0] * area / n / n * out)[..., None]


@pytest.mark.parametrize("kind", ["textbook", "physical"])
def test_area_light_converges_within_its_standard_error(kind):
    scene, geo = plane_scene([AREA], material={"kd": list(KD), "ka": 0.0},
                             reference={"kind": kind, "spp": 64}, width=24, height=18)
    cam = camera_from_config(scene.camera, 24, 18)
    p, hit = plane_hits(cam, (0, 0, 0), (0, 1, 0), half=2.0, center=(0, 0, 0),
                        axes=[(1, 0, 0), (0, 0, 1)])
    arrays, info = render_job(scene, geo, aovs=True)
    assert (info["batches"], info["spp_per_batch"]) == batch_plan(64) == (16, 4)
    inner = hit & (arrays["alpha"] > 0.999)  # whole pixel on the plane: no edge coverage
    want = _area_closed_form(p)
    got, se = arrays["rgb"][inner], arrays["stderr"][inner]
    assert np.all(se > 0)
    # the closed form sits at a pixel centre, the render averages the pixel: allow the
    # footprint's variation on top of the noise
    z = (got - want[inner]) / np.sqrt(se ** 2 + (2e-3 * want[inner]) ** 2)
    assert 0.25 < np.mean(z ** 2) < 4.0, np.mean(z ** 2)  # stderr neither too small nor too big
    assert np.mean(np.abs(got - want[inner]) / want[inner]) < 0.03


def test_batch_plan():
    assert batch_plan(256) == (16, 16)
    assert batch_plan(128) == (8, 16)
    assert batch_plan(1) == (1, 1)
    b, s = batch_plan(10)
    assert b * s in (9, 16) and int(np.sqrt(s)) ** 2 == s


def test_transparency_composites_layers():
    front_v, f = quad(1.0, y=0.5)
    back_v, bf = quad(1.6, y=0.0)
    cam = {"type": "orthographic", "origin": [0.0, 3.0, 0.0], "target": [0, 0, 0],
           "up": [0, 0, -1], "height": 2.0}
    light = {"type": "directional", "direction": [0.0, -1.0, 0.0], "intensity": [1, 1, 1]}
    mats = {"glass": {"kd": [0.9, 0.1, 0.1], "ka": 0.0, "opacity": 0.4},
            "wall": {"kd": [0.1, 0.8, 0.2], "ka": 0.0}}
    bg = [0.1, 0.2, 0.3]
    scene = make_scene([polygon_object(front_v, f, "glass"), polygon_object(back_v, bf, "wall")],
                       mats, [light], cam, 32, 32,
                       image={"width": 32, "height": 32, "background": bg})
    geo = make_geometry([(front_v, f, False, None, "glass"), (back_v, bf, False, None, "wall")])
    arrays, _ = render_job(scene, geo, pixel_centres=True)
    rgb, ids = arrays["rgb"], arrays["object_id"]
    glass, wall, none = ids == 0, ids == 1, ids == -1
    assert glass.sum() == 16 * 16 and wall.sum() > 100 and none.sum() > 100
    kd_g, kd_w = np.array([0.9, 0.1, 0.1]), np.array([0.1, 0.8, 0.2])
    np.testing.assert_allclose(rgb[glass], np.broadcast_to(0.4 * kd_g + 0.6 * kd_w, (256, 3)),
                               rtol=1e-5)
    np.testing.assert_allclose(rgb[wall], np.broadcast_to(kd_w, (wall.sum(), 3)), rtol=1e-5)
    np.testing.assert_allclose(rgb[none], np.broadcast_to(bg, (none.sum(), 3)), rtol=1e-6)


def test_glass_over_background():
    bg = np.array([0.1, 0.2, 0.3])
    v, f = quad(1.0)
    cam = {"type": "orthographic", "origin": [0.0, 3.0, 0.0], "target": [0, 0, 0],
           "up": [0, 0, -1], "height": 2.0}
    light = {"type": "directional", "direction": [0.0, -1.0, 0.0], "intensity": [1, 1, 1]}
    scene = make_scene([polygon_object(v, f)], {"m": {"kd": [0.9, 0.1, 0.1], "opacity": 0.4,
                                                      "ka": 0.0}},
                       [light], cam, 16, 16, image={"width": 16, "height": 16,
                                                    "background": bg.tolist()},
                       reference={"spp": 16})
    geo = make_geometry([(v, f, False, None, "m")])
    arrays, _ = render_job(scene, geo)
    inside = arrays["object_id"] == 0
    np.testing.assert_allclose(arrays["alpha"][inside], 0.4, rtol=1e-5)
    np.testing.assert_allclose(arrays["rgb"][inside],
                               np.broadcast_to(0.4 * np.array([0.9, 0.1, 0.1]) + 0.6 * bg,
                                               (inside.sum(), 3)), rtol=1e-5)
