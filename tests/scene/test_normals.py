"""Face normals, degenerate faces, vertex merging, smooth normals, closedness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderlab.scene.normals import (degenerate_faces, face_normals, is_closed,
                                     merge_vertices, polygon_normals_centroids, signed_volume,
                                     split_by_polygon, vertex_normals)
from renderlab.scene.shapes import cube, icosphere, plane, uv_sphere
from renderlab.scene.transform import rotation_matrix
from tests.helpers import tol


# ----------------------------------------------------------------------------- face normals
def test_face_normals_right_hand_rule_and_degenerate_zero():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 1], [0, 1, 3], [1, 1, 2]])
    n = face_normals(v, f)
    np.testing.assert_array_equal(n[:2], [[0, 0, 1], [0, 0, -1]])
    np.testing.assert_array_equal(n[2:], 0.0)                  # collinear, repeated index
    np.testing.assert_array_equal(degenerate_faces(v, f), [False, False, True, True])


def test_degenerate_test_is_scale_free():
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    f = np.array([[0, 1, 2]])
    for s in (1e-8, 1.0, 1e8):
        assert not degenerate_faces(tri * s, f)[0]
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-14, 0]])
    assert degenerate_faces(sliver, f)[0]
    thin = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-9, 0]])      # thin but real
    assert not degenerate_faces(thin, f)[0]
    point = np.zeros((3, 3))                                    # all three equal: 0 <= 0
    assert degenerate_faces(point, f)[0]


# ----------------------------------------------------------------------------- merging
def test_merge_identity_when_nothing_coincides():
    v, _, _ = icosphere(3)
    index, rep = merge_vertices(v)
    np.testing.assert_array_equal(index, np.arange(len(v)))
    np.testing.assert_array_equal(rep, np.arange(len(v)))


def test_merge_groups_near_and_exact_duplicates_across_zero():
    # -2.4e-16 and 0 straddle a grid cell boundary at 0: a rounding merge would miss them.
    v = np.array([[0.0, 0, 0], [1, 1, 1], [-2.4e-16, 0, 0], [1, 1, 1], [0.5, 0.5, 0.5],
                  [0.5 + 1e-6, 0.5, 0.5]])
    index, rep = merge_vertices(v)
    np.testing.assert_array_equal(index, [0, 1, 0, 1, 2, 3])
    np.testing.assert_array_equal(rep, [0, 1, 4, 5])


def test_merge_is_transitive_and_relative_to_size():
    eps = tol.merge_vertices * math.sqrt(3) * 1e6            # diagonal of the box below
    v = np.array([[0, 0, 0], [1e6, 1e6, 1e6], [0.6 * eps, 0, 0], [1.2 * eps, 0, 0],
                  [3.0 * eps, 0, 0]])
    index, rep = merge_vertices(v)
    np.testing.assert_array_equal(index, [0, 1, 0, 0, 2])     # chain 0-2-3 joins; 4 apart


def test_merge_far_from_the_origin():
    # Translated far away the seam still merges, and nothing else does.
    v, f, _ = uv_sphere(6, 8)
    index, rep = merge_vertices(v + [1e7, -3e6, 5e6])
    assert len(rep) == 2 + 5 * 8


def test_merge_many_copies_of_one_point():
    v = np.concatenate([np.zeros((5000, 3)), np.eye(3)])
    v[:5000, 0] += np.random.default_rng(1).uniform(0, 1e-12, 5000)
    index, rep = merge_vertices(v)
    assert len(rep) == 4 and (index[:5000] == 0).all()


# ----------------------------------------------------------------------------- smooth normals
@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("weighting", ["angle", "area"])
def test_icosphere_smooth_normals_exact_where_symmetric(k, weighting):
    # Levels 0 and 1: every vertex has two mirror planes through its radius, so any
    # symmetric weighting gives exactly the radial direction.
    v, f, _ = icosphere(k)
    np.testing.assert_allclose(vertex_normals(v, f, weighting), v, rtol=0, atol=tol.f64)


def test_icosphere_smooth_normals_converge_to_position():
    # Deeper levels are not symmetric at every vertex: the weighted normal deviates from
    # the radius by O(edge length). Measured: ~0.5 * mean edge, halving per level.
    errors = []
    for k in range(2, 7):
        v, f, _ = icosphere(k)
        n = vertex_normals(v, f, "angle")
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=tol.f64_short)
        errors.append(np.linalg.norm(n - v, axis=1).max())
        edge = np.linalg.norm(v[f[:, 0]] - v[f[:, 1]], axis=1).mean()
        assert errors[-1] < edge
        assert (np.einsum("ij,ij->i", n, v) > 0.999).all()
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert ((ratios > 1.8) & (ratios < 2.2)).all()


def test_uv_sphere_seam_is_smooth_after_merging():
    stacks, slices = 9, 12
    v, f, _ = uv_sphere(stacks, slices)
    index, rep = merge_vertices(v)
    n = vertex_normals(v[rep], index[f])[index]              # back on the unmerged indexing
    ring = 2 + np.arange((stacks - 1) * (slices + 1)).reshape(stacks - 1, slices + 1)
    # The tessellation is symmetric under rotation by 2 pi / slices about y: the normal at
    # longitude j must be the normal at longitude 0 turned by j steps, seam included.
    for j in range(slices + 1):
        r = rotation_matrix([0, 1, 0], 360.0 * j / slices)
        np.testing.assert_allclose(n[ring[:, j]], n[ring[:, 0]] @ r.T, atol=tol.f64)
    np.testing.assert_allclose(n[0], [0, 1, 0], atol=tol.ulp)
    # Without merging, the seam vertices see only one side: the test above would fail.
    raw = vertex_normals(v, f)
    assert np.abs(raw[ring[:, 0]] - n[ring[:, 0]]).max() > 0.1


def test_cube_corner_angle_weighting_is_triangulation_independent():
    v, f, _ = cube()
    n_angle = vertex_normals(v, f, "angle")
    np.testing.assert_allclose(n_angle, v / math.sqrt(3), atol=tol.ulp)
    # Area weighting counts a square twice where both its triangles touch the corner.
    n_area = vertex_normals(v, f, "area")
    assert np.abs(n_area - v / math.sqrt(3)).max() > 0.05
    np.testing.assert_allclose(np.linalg.norm(n_area, axis=1), 1.0)


def test_area_weighting_by_hand():
    # Two triangles meeting at vertex 0: areas 1/2 (normal +z) and 2 (normal +x).
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 2, 0], [0, 0, 2]], float)
    f = np.array([[0, 1, 2], [0, 3, 4]])
    n = vertex_normals(v, f, "area")
    expected = np.array([2.0, 0, 0.5]) / math.hypot(2.0, 0.5)
    np.testing.assert_allclose(n[0], expected)
    n = vertex_normals(v, f, "angle")                          # both corners 90 degrees
    np.testing.assert_allclose(n[0], np.array([1.0, 0, 1]) / math.sqrt(2))


def test_cancelling_normals_fall_back_to_largest_face_without_nan():
    # A sheet with both windings (back to back) plus a larger back-facing triangle at 0.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-3, 0, 0], [0, -3, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 1]])
    n = vertex_normals(v, f)
    assert np.isfinite(n).all()
    np.testing.assert_array_equal(n[:3], [[0, 0, 1]] * 3)       # tie: the first face
    np.testing.assert_array_equal(n[3:], 0.0)                   # unused vertices
    # Two cancelling pairs at vertex 0; the larger pair's first face (-z) wins there.
    f2 = np.array([[0, 1, 2], [0, 2, 1], [0, 4, 3], [0, 3, 4]])
    n = vertex_normals(v, f2)
    assert np.isfinite(n).all()
    np.testing.assert_array_equal(n[0], [0, 0, -1])
    np.testing.assert_array_equal(n[1:3], [[0, 0, 1]] * 2)
    np.testing.assert_array_equal(n[3:], [[0, 0, -1]] * 2)
    for weighting in ("angle", "area"):
        assert np.isfinite(vertex_normals(v, f2, weighting)).all()


def test_vertex_normals_ignore_degenerate_faces():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], float)
    f = np.array([[0, 1, 2], [0, 1, 3], [1, 1, 1]])
    n = vertex_normals(v, f)
    assert np.isfinite(n).all()
    np.testing.assert_allclose(n[:3], [[0, 0, 1]] * 3)
    np.testing.assert_array_equal(n[3], 0.0)
    with pytest.raises(ValueError, match="weighting"):
        vertex_normals(v, f, "uniform")


# ----------------------------------------------------------------------------- closedness
def test_closed_detection():
    v, f, _ = cube()
    assert is_closed(f)
    assert not is_closed(f[1:])                                # one triangle missing
    assert not is_closed(f[2:])                                # one square missing
    flipped = f.copy()
    flipped[0] = flipped[0, [0, 2, 1]]
    assert not is_closed(flipped)                              # inconsistent orientation
    assert not is_closed(np.concatenate([f, f]))               # every edge in four faces
    assert is_closed(f[:, [0, 2, 1]])                          # inside out is still closed...
    assert signed_volume(v, f[:, [0, 2, 1]]) == -8.0           # ...with negative volume
    assert not is_closed(plane()[1])
    assert not is_closed(np.zeros((0, 3), int))
    assert not is_closed(np.array([[0, 0, 1], [0, 1, 0]]))     # degenerate faces never close


def test_closed_needs_merged_vertices():
    v, f, _ = uv_sphere(6, 8)
    assert not is_closed(f)                                    # seam split: open
    index, _ = merge_vertices(v)
    assert is_closed(index[f])


# ----------------------------------------------------------------------------- polygons
def test_polygon_normal_and_area_weighted_centroid():
    # An L-shaped (non-convex) hexagon fan-triangulated from a convex corner, plus a square.
    pts = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0],
                    [5, 0, 0], [6, 0, 0], [6, 1, 0], [5, 1, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5], [6, 7, 8], [6, 8, 9]])
    fp = np.array([0, 0, 0, 0, 1, 1])
    n, c = polygon_normals_centroids(pts, f, fp, 2)
    np.testing.assert_allclose(n, [[0, 0, 1], [0, 0, 1]])
    # L = 2x1 rectangle (centroid (1, .5)) + 1x1 square (centroid (.5, 1.5)): area 3.
    np.testing.assert_allclose(c[0], [(2 * 1 + 1 * 0.5) / 3, (2 * 0.5 + 1 * 1.5) / 3, 0])
    np.testing.assert_allclose(c[1], [5.5, 0.5, 0])


def test_polygon_without_area_has_zero_normal_and_finite_centroid():
    pts = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    n, c = polygon_normals_centroids(pts, np.array([[0, 1, 2]]), np.array([0]), 1)
    np.testing.assert_array_equal(n, 0.0)
    np.testing.assert_allclose(c, [[1, 0, 0]])


def test_split_by_polygon():
    f = np.array([[0, 1, 2], [0, 2, 3], [1, 4, 2]])
    src, owner, nf = split_by_polygon(f, np.array([0, 0, 1]), 5)
    np.testing.assert_array_equal(src[nf], f)                  # same corners
    np.testing.assert_array_equal(owner[nf], [[0] * 3, [0] * 3, [1] * 3])
    assert len(src) == 4 + 3                                   # polygon 0: 4, polygon 1: 3


def test_one_triangle_polygon_fast_paths_match_the_general_kernels():
    v, f, _ = icosphere(2)
    ids = np.arange(len(f))
    n_fast, c_fast = polygon_normals_centroids(v, f, ids, len(f))
    n_gen, c_gen = polygon_normals_centroids(v, f, ids[::-1].copy(), len(f))
    np.testing.assert_allclose(n_fast, n_gen[::-1], atol=tol.ulp)
    np.testing.assert_allclose(c_fast, c_gen[::-1], atol=tol.ulp)
    src, owner, nf = split_by_polygon(f, ids, len(v))
    src2, owner2, nf2 = split_by_polygon(f, ids[::-1].copy(), len(v))
    np.testing.assert_array_equal(src[nf], f)
    np.testing.assert_array_equal(src2[nf2], f)
    np.testing.assert_array_equal(owner[nf][:, 0], ids)
    assert len(src) == len(src2) == 3 * len(f)
