"""The whole scene scaled (objects, camera, near/far, light positions; point-light
intensities by s^2 so that inverse-square falloff is unchanged) renders the unscaled image.

Bound: every method gives the same visible-object ids as the unscaled render and image
values within ``IMAGE_BOUND`` (1e-6: a few float32 roundings of values <= 1; measured 0 at
1e6 and 1e-6 on this scene); view-space depth scales with relative error within
``DEPTH_BOUND`` (two float32 ulps). A power-of-two scale is exact in floating point: the
image must be bitwise identical.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.stress.common import (VIS, assert_finite, examples, measure, render_every_method,
                                 scene)

IMAGE_BOUND = 1e-6
DEPTH_BOUND = 2.4e-7
SIZE = 32


def scaled_scene(s: float, size: int = SIZE):
    """Sphere, rotated cube and ground plane, point + directional light, all scaled by s."""
    objects = [
        {"shape": {"type": "sphere", "subdivisions": 3}, "material": "m", "smooth": True,
         "transform": {"scale": 0.8 * s, "translate": [-0.5 * s, 0.1 * s, 0]}},
        {"shape": {"type": "cube"}, "material": "m",
         "transform": {"scale": 0.5 * s, "rotate": {"axis": [1, 1, 0], "angle": 30},
                       "translate": [0.8 * s, -0.2 * s, -0.5 * s]}},
        {"shape": {"type": "plane", "size": [6 * s, 6 * s]}, "material": "m",
         "transform": {"translate": [0, -1 * s, 0]}}]
    return scene(objects, width=size, height=size,
                 camera={"type": "perspective", "origin": [1 * s, 2 * s, 5 * s],
                         "target": [0, 0, 0], "fov": 45, "near": 0.1 * s, "far": 100 * s},
                 lights=[{"type": "ambient", "intensity": 0.1},
                         {"type": "point", "position": [2 * s, 4 * s, 3 * s],
                          "intensity": 20 * s * s},
                         {"type": "directional", "direction": [-0.3, -0.5, -1],
                          "intensity": 0.5}])


@pytest.fixture(scope="module")
def unscaled():
    return render_every_method(scaled_scene(1.0))


def compare(base, scaled, s):
    """(max image difference, max relative depth error) over methods; asserts ids."""
    worst_img = worst_depth = 0.0
    for m in VIS:
        a, b = base[m], scaled[m]
        assert_finite(b)
        assert np.array_equal(a.object_id, b.object_id), (m, s)
        seen = a.object_id >= 0
        worst_img = max(worst_img, float(np.abs(a.image - b.image).max()))
        rel = np.abs(a.depth[seen].astype(float) * s - b.depth[seen]) / (a.depth[seen] * s)
        worst_depth = max(worst_depth, float(rel.max()))
    return worst_img, worst_depth


@pytest.mark.parametrize("s", [1e6, 1e-6])
def test_scaled_scene_matches_unscaled(unscaled, s):
    img, depth = compare(unscaled, render_every_method(scaled_scene(s)), s)
    measure(f"scale {s:g}", f"max |image - unscaled| {img:.3g} (bound {IMAGE_BOUND:g}), "
                            f"depth rel err {depth:.3g} (bound {DEPTH_BOUND:g}), ids identical")
    assert img <= IMAGE_BOUND and depth <= DEPTH_BOUND


@pytest.mark.parametrize("s", [2.0 ** 20, 2.0 ** -20])
def test_power_of_two_scale_is_bitwise(unscaled, s):
    scaled = render_every_method(scaled_scene(s))
    for m in VIS:
        assert np.array_equal(unscaled[m].image, scaled[m].image), m


@examples(3, full=40)
@given(log_s=st.floats(-6.0, 6.0))
def test_any_scale_matches_unscaled(unscaled, log_s):
    s = 10.0 ** log_s
    img, depth = compare(unscaled, render_every_method(scaled_scene(s)), s)
    assert img <= IMAGE_BOUND and depth <= DEPTH_BOUND
