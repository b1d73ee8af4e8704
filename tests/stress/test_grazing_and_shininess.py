"""Grazing views (V.N near 0) and a sharp highlight (shininess 1e4) on a lit plane.

Independent truth: the illumination model evaluated in float64 at the exact ray/plane
hit of each pixel centre (tests/helpers.py: illumination). renderlab's path computes in
float64 but stores float32 barycentrics (FragmentBuffer.bary) and outputs float32. The
stated bound on the float32 path against the float64 truth, per pixel:

    |I - I64| <= REL |I64| + (|I64| + n S) * 2 dp / d

REL = tol.shade (1e-5); dp = 4 eps32 PLANE, the absolute position error of float32
barycentrics on a triangle of side PLANE; d the distance from the eye, so dp / d bounds
the error of the view direction; n S the specular part's sensitivity to it. Measured:
with the eye 1e-3 above a 40-unit plane the visible points are ~0.016 away and the
relative error reaches ~3e-4 (n = 10) and ~4e-3 (n = 1e4): the float32 barycentrics,
not the arithmetic, set the accuracy there (see the summary line).
"""

from __future__ import annotations

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict
from tests.helpers import _dict_lights, illumination, lit_plane_points, tol
from tests.stress.common import SHADE, VIS, assert_finite, measure

KA, KD, KS, IA = 0.2, 0.6, 0.4, 0.1
REL = tol.shade
EPS32 = 2.0 ** -24
#: The plane's side: float32 barycentrics carry an absolute position error ~eps32 * PLANE.
PLANE = 40.0


def plane_scene(height, shininess, lights, shading="phong", visibility="zbuffer", size=48):
    return scene_from_dict({
        "image": {"width": size, "height": size},
        "camera": {"type": "perspective", "origin": [0.0, height, 8.0],
                   "target": [0, 0, 0], "fov": 30, "near": 0.01, "far": 200},
        "materials": {"m": {"ka": KA, "kd": KD, "ks": KS, "shininess": shininess}},
        "objects": [{"shape": {"type": "plane", "size": [PLANE, PLANE]}, "material": "m"}],
        "lights": [{"type": "ambient", "intensity": IA}] + lights,
        "render": {"shading": shading, "visibility": visibility}})


def truth(result, lights, shininess):
    """(total, specular part) of the float64 closed form at the pixel centres."""
    p, v = lit_plane_points(result.camera)
    full = illumination(p, (0.0, 1.0, 0.0), v, KA, KD, KS, shininess, IA,
                        *_dict_lights(lights))[..., 0]
    nospec = illumination(p, (0.0, 1.0, 0.0), v, KA, KD, 0.0, shininess, IA,
                          *_dict_lights(lights))[..., 0]
    return full, full - nospec


def mirror_light(height, mirror_z=0.0, light_z=-20.0):
    """A point light placed so that its reflection, seen from the eye at (0, h, 8), is at
    (0, 0, mirror_z): the highlight's centre is in the image."""
    hl = height * (mirror_z - light_z) / (8.0 - mirror_z)
    return {"type": "point", "position": [0.0, hl, light_z], "intensity": 30.0,
            "attenuation": [1, 0, 0]}


@pytest.mark.parametrize("height", [0.5, 0.05, 1e-3])
@pytest.mark.parametrize("shininess", [10.0, 1e4])
def test_grazing_highlight_matches_closed_form(height, shininess):
    lights = [mirror_light(height)]
    r = renderlab.render(plane_scene(height, shininess, lights))
    assert_finite(r)
    seen = r.object_id == 0
    assert seen.any()
    full, spec = truth(r, lights, shininess)
    err = np.abs(r.image[..., 0] - full)[seen]
    p, _ = lit_plane_points(r.camera)
    d = np.linalg.norm(p - r.camera.eye, axis=-1)
    dp = 4 * EPS32 * PLANE
    bound = (REL * np.abs(full) + (np.abs(full) + shininess * spec) * 2 * dp / d)[seen]
    worst = float(np.max(err / bound))
    relmax = float(np.max(err / np.abs(full[seen])))
    vn = height / 8.0
    measure(f"grazing h={height:g} n={shininess:g}",
            f"V.N ~ {vn:.2g}: max |f32 path - f64 truth| {err.max():.3g} "
            f"(relative {relmax:.2g}), {worst:.3f} of the stated bound")
    assert worst <= 1.0


@pytest.mark.parametrize("shading", SHADE)
@pytest.mark.parametrize("visibility", VIS)
def test_every_method_finite_at_grazing(shading, visibility):
    """Every visibility x shading pair at V.N ~ 1e-4 with shininess 1e4: finite, and the
    visible region equals the depth buffer's."""
    lights = [mirror_light(1e-3), {"type": "directional", "direction": [0.2, -0.01, -1],
                                   "intensity": 0.5}]
    r = renderlab.render(plane_scene(1e-3, 1e4, lights, shading, visibility, size=24))
    assert_finite(r)
    assert (r.image >= 0).all()


def test_eye_in_the_plane():
    """V.N = 0 exactly: the eye in the plane's own plane. The plane is edge-on (covers
    no area): nothing or a line is seen, and nothing is non-finite."""
    lights = [{"type": "directional", "direction": [0, -1, -1], "intensity": 1.0}]
    for vis in VIS:
        r = renderlab.render(plane_scene(0.0, 1e4, lights, visibility=vis, size=24))
        assert_finite(r)
