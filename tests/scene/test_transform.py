"""Object-to-world transforms: order, rotation sense, normals, mirrors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from renderlab.config.schema import Transform
from renderlab.scene.build import build_geometry
from renderlab.scene.normals import face_geometry, is_closed, merge_vertices, signed_volume
from renderlab.scene.shapes import cube, icosphere
from renderlab.scene.transform import (flips_winding, normal_matrix, rotation_matrix,
                                       transform_matrix, transform_mesh, transform_normals,
                                       transform_points)
from tests.helpers import examples_in_suite, make_scene, tol


def test_rotation_is_right_handed_degrees():
    np.testing.assert_allclose(rotation_matrix([0, 0, 1], 90) @ [1, 0, 0], [0, 1, 0], atol=tol.ulp)
    np.testing.assert_allclose(rotation_matrix([1, 0, 0], 90) @ [0, 1, 0], [0, 0, 1], atol=tol.ulp)
    np.testing.assert_allclose(rotation_matrix([0, 1, 0], 90) @ [0, 0, 1], [1, 0, 0], atol=tol.ulp)
    # axis need not be unit; 120 degrees about (1,1,1) cycles the axes x -> y -> z
    np.testing.assert_allclose(rotation_matrix([2, 2, 2], 120) @ [1, 0, 0], [0, 1, 0], atol=tol.ulp)


def test_transform_order_scale_rotate_translate_by_hand():
    t = Transform.model_validate({"scale": [2, 3, 4],
                                  "rotate": [{"axis": [0, 0, 1], "angle": 90},
                                             {"axis": [1, 0, 0], "angle": 90}],
                                  "translate": [10, 20, 30]})
    m = transform_matrix(t)
    # p = (1, 1, 1): scale -> (2, 3, 4); rot z 90: (x, y, z) -> (-y, x, z) = (-3, 2, 4);
    # rot x 90: (x, y, z) -> (x, -z, y) = (-3, -4, 2); translate -> (7, 16, 32).
    np.testing.assert_allclose(transform_points(m, np.array([[1.0, 1.0, 1.0]])), [[7, 16, 32]],
                               atol=tol.f64)
    np.testing.assert_array_equal(m[3], [0, 0, 0, 1])


def test_single_rotation_and_scalar_scale():
    t = Transform.model_validate({"scale": 2, "rotate": {"axis": [0, 1, 0], "angle": 180}})
    np.testing.assert_allclose(transform_points(transform_matrix(t), np.array([[1.0, 0, 0]])),
                               [[-2, 0, 0]], atol=tol.f64)


vec = st.tuples(*[st.floats(-3, 3, allow_nan=False)] * 3)
scale = st.tuples(*[st.one_of(st.floats(0.2, 4), st.floats(-4, -0.2))] * 3)


@settings(max_examples=examples_in_suite(60), deadline=None)
@given(scale, vec, st.floats(-360, 360), vec, vec)
def test_inverse_transpose_normals_stay_perpendicular(s, axis, angle, t1, t2):
    if np.linalg.norm(axis) < 1e-3 or np.linalg.norm(np.cross(t1, t2)) < 1e-3:
        return
    t = Transform.model_validate({"scale": list(s), "rotate": {"axis": list(axis), "angle": angle},
                                  "translate": [1, 2, 3]})
    m = transform_matrix(t)
    n = np.cross(t1, t2)[None, :]
    nw = transform_normals(m, n)
    tangents = np.array([t1, t2]) @ m[:3, :3].T
    assert np.linalg.norm(nw) == pytest.approx(1.0)
    np.testing.assert_allclose(tangents @ nw[0], 0.0,
                               atol=tol.f64 * np.linalg.norm(tangents, axis=1).max())
    # Same side: the new normal points where the transformed (t1 x t2) frame says it does,
    # i.e. it agrees with the right-hand rule on transformed tangents times det sign.
    side = np.dot(np.cross(tangents[0], tangents[1]), nw[0]) * np.sign(np.linalg.det(m[:3, :3]))
    assert side > 0


def test_normals_under_nonuniform_scale_by_hand():
    # Plane x + y = 0 has normal (1, 1, 0); scale x by 2 keeps the plane through
    # (2, -1, 0) and (0, 0, 1): normal (1, 2, 0) / sqrt(5).
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(transform_normals(m, np.array([[1.0, 1.0, 0.0]])),
                               [[1 / math.sqrt(5), 2 / math.sqrt(5), 0]], atol=tol.ulp)
    np.testing.assert_allclose(normal_matrix(m), np.diag([0.5, 1, 1]))
    assert transform_normals(m, np.zeros((1, 3))).tolist() == [[0.0, 0.0, 0.0]]


@pytest.mark.parametrize("scale", [[-1, 1, 1], [1, -2, 1], [-1, -1, -1], [3, 1, -0.5]])
def test_mirror_flips_winding_and_keeps_outward_normals(scale):
    m = transform_matrix(Transform.model_validate({"scale": scale, "translate": [5, 0, 0]}))
    assert flips_winding(m)
    v, f, _ = cube()
    wv, wf = transform_mesh(m, v, f)
    assert signed_volume(wv, wf) == pytest.approx(8 * abs(np.prod(scale)))
    cross, area2, _ = face_geometry(wv, wf)
    centroid = wv[wf].mean(axis=1) - [5, 0, 0]
    assert (np.einsum("ij,ij->i", cross, centroid) > 0).all()
    index, _ = merge_vertices(wv)
    assert is_closed(index[wf])


def test_proper_transform_keeps_winding():
    m = transform_matrix(Transform.model_validate({"scale": [-1, -1, 1]}))   # det +1
    assert not flips_winding(m)
    v, f, _ = cube()
    assert transform_mesh(m, v, f)[1] is f


def test_world_face_normals_equal_inverse_transpose_of_object_normals():
    t = {"scale": [1, 3, -0.5], "rotate": [{"axis": [1, 2, 3], "angle": 37}],
         "translate": [1, -2, 4]}
    g = build_geometry(make_scene({"shape": {"type": "sphere", "subdivisions": 2},
                                   "transform": t}))
    v, f, _ = icosphere(2)
    cross, area2, _ = face_geometry(v, f)
    expected = transform_normals(transform_matrix(Transform.model_validate(t)),
                                 cross / area2[:, None])
    np.testing.assert_allclose(g.face_normals, expected, atol=tol.f64)
    assert g.object_closed[0]


def test_mirrored_smooth_sphere_normals_point_outward():
    g = build_geometry(make_scene({"shape": {"type": "sphere", "subdivisions": 3},
                                   "smooth": True,
                                   "transform": {"scale": [-2, 1, 1], "translate": [0, 3, 0]}}))
    p = g.vertices - [0, 3, 0]
    grad = p / np.array([4.0, 1.0, 1.0])          # gradient of x^2/4 + y^2 + z^2
    assert (np.einsum("ij,ij->i", g.normals, grad) > 0).all()
    assert (np.einsum("ij,ij->i", g.face_normals, g.polygon_centroids[g.face_polygon]
                      - [0, 3, 0]) > 0).all()
