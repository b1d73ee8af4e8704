"""Cameras far away with a narrow field of view, and almost touching a surface.

Independent truth: the float64 ray caster (tests/helpers.py: raycast) picks the visible
triangle at each sample; every method must agree with it away from edges (barycentric
margin 1e-6) and with the depth buffer everywhere.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.stress.common import (DEPTH_METHODS, assert_finite, examples, measure, oracle_mismatch,
                                 render_every_method, scene)

SIZE = 32
SPHERE = {"shape": {"type": "sphere", "subdivisions": 2}, "material": "m", "smooth": True}
BOX = {"shape": {"type": "cube"}, "material": "m",
       "transform": {"scale": 0.4, "rotate": {"axis": [0, 1, 1], "angle": 25},
                     "translate": [0.6, 0.3, 1.1]}}


def far_camera(distance):
    """Looking at the unit sphere from ``distance``, fov framing radius 1.3."""
    fov = 2 * math.degrees(math.atan(1.3 / distance))
    origin = [0.03 * distance, 0.02 * distance, distance]
    d = math.dist(origin, (0, 0, 0))
    return {"type": "perspective", "origin": origin, "target": [0, 0, 0], "fov": fov,
            "near": d - 5, "far": d + 5}


def check(results):
    ref = results["zbuffer"]
    assert (ref.object_id >= 0).any()
    for m, r in results.items():
        assert_finite(r)
        if m not in DEPTH_METHODS:  # back-face culling alone does not resolve overlaps
            continue
        assert np.array_equal(r.object_id, ref.object_id), m
        assert oracle_mismatch(r) == 0, m


@pytest.mark.parametrize("distance", [1e4, 1e5])
def test_far_narrow_camera(distance):
    results = render_every_method(scene([SPHERE, BOX], width=SIZE, height=SIZE,
                                        camera=far_camera(distance)))
    check(results)
    measure(f"camera at {distance:g}", f"fov {far_camera(distance)['fov']:.3g} deg: ids "
            f"equal the float64 ray caster away from edges under every depth method")


@examples(3, full=40)
@given(log_d=st.floats(2.0, 5.0))
def test_far_narrow_camera_any_distance(log_d):
    check(render_every_method(scene([SPHERE, BOX], width=SIZE, height=SIZE,
                                    camera=far_camera(10.0 ** log_d))))


@pytest.mark.parametrize("gap", [1e-3, 1e-5])
def test_camera_almost_touching_a_plane(gap):
    """The eye ``gap`` above a big plane, looking obliquely down, near = gap / 10: the
    plane fills the bottom of the image; a cube stands on it further away."""
    plane = {"shape": {"type": "plane", "size": [20, 20]}, "material": "m"}
    cube = {"shape": {"type": "cube"}, "material": "m",
            "transform": {"scale": 0.5, "translate": [0, 0.5, -3]}}
    cam = {"type": "perspective", "origin": [0.01, gap, 0.0], "target": [0, -0.3, -2],
           "fov": 60, "near": gap / 10, "far": 100}
    results = render_every_method(scene([plane, cube], width=SIZE, height=SIZE, camera=cam))
    check(results)
    ref = results["zbuffer"]
    assert (ref.object_id[-1] == 0).all(), "the plane must cover the bottom row"


def test_camera_inside_near_of_a_face():
    """A face closer than near is clipped away, not drawn, and not a NaN: the eye right
    in front of a quad (distance near / 2) sees what is behind it."""
    quad = {"shape": {"type": "plane", "size": [4, 4]}, "material": "m",
            "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90},
                          "translate": [0, 0, 0.95]}}
    back = {"shape": {"type": "plane", "size": [8, 8]}, "material": "m",
            "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90}}}
    cam = {"type": "perspective", "origin": [0, 0, 1], "target": [0, 0, 0], "fov": 40,
           "near": 0.1, "far": 10}
    results = render_every_method(scene([quad, back], width=SIZE, height=SIZE, camera=cam,
                                        backface_culling="off"))
    check(results)
    assert (results["zbuffer"].object_id == 1).all()
