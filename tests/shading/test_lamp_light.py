"""An area light from an emissive object (``from_object``) in the render: the same light as
the hand-written rectangle, the lamp drawn with its emission, the floor lit by the closed
form of the rectangle's irradiance."""

import math

import numpy as np
import pytest

import renderlab
from renderlab.scene.camera import camera_from_config
from tests.helpers import lit_plane_points, make_scene, tol

H = 2.0                                    # the lamp's height above the floor y = 0
X0, X1, Z0, Z1 = -0.5, 0.5, -0.25, 0.25    # its extent
EMISSION = (3.0, 2.5, 2.0)
KD = (0.6, 0.5, 0.4)
LAMP = {"name": "lamp", "material": "glow",
        "shape": {"type": "polygons", "faces": [[0, 1, 2, 3]],   # wound to face -y
                  "vertices": [[X0, H, Z0], [X1, H, Z0], [X1, H, Z1], [X0, H, Z1]]}}
FLOOR = {"name": "floor", "shape": {"type": "plane", "size": [8, 8]}, "material": "m"}
MATERIALS = {"m": {"kd": list(KD), "ka": 0.0, "ks": 0.0},
             "glow": {"kd": 0.0, "ka": 0.0, "ks": 0.0, "emission": list(EMISSION)}}
#: Below the lamp, looking at the floor under it.
LOW = {"origin": [0.3, 1.2, 3.5], "target": [0.0, 0.0, 0.2], "fov": 55}
#: Above, seeing the lamp's back (emission is drawn on both sides) and the floor around.
HIGH = {"origin": [0.4, 5.0, 3.0], "target": [0.0, 1.0, 0.0], "fov": 45}


def _scene(light, camera=LOW, size=(40, 30), **render):
    return make_scene([FLOOR, LAMP], MATERIALS, [light], camera, *size,
                      render={"shading": "phong", **render})


def corner_form(a, b, h):
    """E / L at a point of a floor on the normal through a corner of a parallel a x b
    rectangle at height h (signed: odd in a and in b), the classic form factor times pi."""
    A, B = abs(a) / h, abs(b) / h
    q = 0.5 * (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
               + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B)))
    return math.copysign(1.0, a) * math.copysign(1.0, b) * q


def rectangle_form(px, pz):
    """E / L at (px, 0, pz) under the lamp: the corner forms' signed sum."""
    g = lambda x, z: corner_form(x - px, z - pz, H)  # noqa: E731
    return g(X1, Z1) - g(X0, Z1) - g(X1, Z0) + g(X0, Z0)


@pytest.mark.parametrize("render", [{}, {"shadows": "ray"}])
@pytest.mark.parametrize("sampling", ["exact", "grid"])
def test_the_light_renders_as_the_hand_written_rectangle(sampling, render):
    mine = {"type": "area", "from_object": "lamp", "samples": 8, "sampling": sampling}
    hand = {"type": "area", "center": [0.0, H, 0.0], "u": [X1 - X0, 0, 0],
            "v": [0, 0, Z1 - Z0], "radiance": [e / math.pi for e in EMISSION], "samples": 8,
            "sampling": sampling}
    for camera in (LOW, HIGH):
        a = renderlab.render(_scene(mine, camera, **render)).image
        b = renderlab.render(_scene(hand, camera, **render)).image
        assert a.max() > 0 and np.array_equal(a, b)


def test_the_lamp_shows_its_emission_and_its_light_reaches_only_the_floor():
    r = renderlab.render(_scene({"type": "area", "from_object": "lamp"}, HIGH))
    lamp = r.object_id == 1
    full = lamp & (r.alpha == 1.0)
    assert full.sum() > 20
    # kd = ka = ks = 0 and its own light is edge-on to it: only the emission
    np.testing.assert_allclose(r.image[full], np.broadcast_to(EMISSION, (full.sum(), 3)),
                               rtol=tol.f32, atol=0)


def test_the_floor_under_the_lamp_gets_the_rectangles_closed_form():
    scene = _scene({"type": "area", "from_object": "lamp", "samples": 4})
    r = renderlab.render(scene)
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    p, _ = lit_plane_points(cam)
    floor = (r.object_id == 0) & (r.alpha == 1.0)
    assert floor.sum() > 600
    want = np.array([[rectangle_form(x, z) for x, z in zip(row[:, 0], row[:, 2])]
                     for row in p])[floor][:, None] * np.multiply(KD, EMISSION) / math.pi
    got = r.image[floor].astype(np.float64)
    assert want.max() > 0.05              # 0.6 * 3 * (0.5 / 2^2) / pi under the centre
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
