"""Primitive builders: counts, canonical placement, outward winding, exact volumes.

Volumes are compared with closed forms of the *tessellated* solids, derived independently
of the builders: a solid made by sweeping a profile polygon P (in the (rho, y) half-plane)
through ``N`` straight segments about +y has volume ``N sin(2 pi / N) * integral_P rho dA``
(the segment between two profile planes maps (rho, y, t) -> (rho c(t), y), whose Jacobian
is rho |c0 x c1| = rho sin(2 pi / N)). That gives the prism, pyramid, UV sphere and torus.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderlab.scene.normals import face_geometry, is_closed, merge_vertices, signed_volume
from renderlab.scene.shapes import (SHAPE_BUILDERS, cone, cube, cylinder, icosphere, plane,
                                    polygon_problems, polygons, torus, uv_sphere)
from renderlab.config.schema import SHAPE_TYPES
from tests.helpers import tol


def closed_merged(v, f):
    index, _ = merge_vertices(v)
    return is_closed(index[f])


def rho_moment(profile):
    """integral of rho dA over a polygon given as (k, 2) (rho, y) vertices (Green)."""
    x, y = profile[:, 0], profile[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    return abs(float(np.sum((x + x1) * cross) / 6.0))


def swept_volume(profile, n):
    return n * math.sin(2 * math.pi / n) * rho_moment(profile)


def test_registry_covers_every_schema_shape_type():
    assert set(SHAPE_BUILDERS) == set(SHAPE_TYPES)


# ----------------------------------------------------------------------------- counts
@pytest.mark.parametrize("k", range(0, 6))
def test_icosphere_counts_and_radius(k):
    v, f, p = icosphere(k)
    assert v.shape == (10 * 4 ** k + 2, 3) and v.dtype == np.float64
    assert f.shape == (20 * 4 ** k, 3)
    np.testing.assert_array_equal(p, np.arange(len(f)))
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, rtol=0, atol=4e-16)
    # Euler characteristic of a sphere, on the unique edges.
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    n_edges = len(np.unique(e, axis=0))
    assert n_edges == 30 * 4 ** k
    assert len(v) - n_edges + len(f) == 2


@pytest.mark.parametrize("stacks,slices", [(2, 3), (3, 4), (8, 12), (17, 5)])
def test_uv_sphere_counts(stacks, slices):
    v, f, p = uv_sphere(stacks, slices)
    assert len(v) == 2 + (stacks - 1) * (slices + 1)
    assert len(f) == 2 * slices * (stacks - 1)
    assert p.max() + 1 == slices * stacks and len(np.unique(p)) == slices * stacks
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=tol.ulp)
    _, area2, degenerate = face_geometry(v, f)
    assert not degenerate.any() and area2.min() > 0          # no zero-area pole triangles
    # After merging, the seam column disappears: one vertex per distinct point.
    index, rep = merge_vertices(v)
    assert len(rep) == 2 + (stacks - 1) * slices


@pytest.mark.parametrize("segments", [3, 4, 7, 32])
def test_cylinder_and_cone_counts(segments):
    s = segments
    v, f, p = cylinder(s)
    assert (len(v), len(f), p.max() + 1) == (2 * s, 4 * s - 4, s + 2)
    assert np.sum(p == s) == s - 2 and np.sum(p == s + 1) == s - 2   # caps: one polygon each
    v, f, p = cylinder(s, caps=False)
    assert (len(v), len(f), p.max() + 1) == (2 * s, 2 * s, s)
    v, f, p = cone(s)
    assert (len(v), len(f), p.max() + 1) == (s + 1, 2 * s - 2, s + 1)
    v, f, p = cone(s, cap=False)
    assert (len(v), len(f), p.max() + 1) == (s + 1, s, s)


def test_cube_plane_torus_counts():
    v, f, p = cube()
    assert (len(v), len(f)) == (8, 12)
    np.testing.assert_array_equal(np.bincount(p), [2] * 6)     # six squares of two triangles
    assert set(map(tuple, v)) == {(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)}
    v, f, p = plane((3.0, 5.0))
    assert (len(v), len(f)) == (4, 2) and set(p) == {0}
    np.testing.assert_array_equal(v.min(0), [-1.5, 0, -2.5])
    np.testing.assert_array_equal(v.max(0), [1.5, 0, 2.5])
    v, f, p = torus(2.0, 0.5, 10, 6)
    assert (len(v), len(f), p.max() + 1) == (60, 120, 60)
    rho = np.hypot(v[:, 0], v[:, 2])
    np.testing.assert_allclose(np.hypot(rho - 2.0, v[:, 1]), 0.5, atol=tol.ulp)


# ----------------------------------------------------------------------------- canonical extent
@pytest.mark.parametrize("build", [lambda: cylinder(9), lambda: cone(9)])
def test_cylinder_cone_along_y_radius_one(build):
    v, f, p = build()
    assert v[:, 1].min() == -1.0 and v[:, 1].max() == 1.0
    rim = v[v[:, 1] == -1.0]
    np.testing.assert_allclose(np.hypot(rim[:, 0], rim[:, 2]), 1.0, atol=tol.ulp)


# ----------------------------------------------------------------------------- volumes
def test_cube_volume_is_exactly_eight():
    v, f, _ = cube()
    assert signed_volume(v, f) == 8.0


@pytest.mark.parametrize("s", [3, 5, 16, 64])
def test_prism_and_pyramid_volumes(s):
    regular_area = s / 2 * math.sin(2 * math.pi / s)
    v, f, _ = cylinder(s)
    assert signed_volume(v, f) == pytest.approx(regular_area * 2.0, rel=1e-13)
    assert swept_volume(np.array([[0, -1], [1, -1], [1, 1], [0, 1]], float), s) == \
        pytest.approx(regular_area * 2.0, rel=1e-13)           # the formula agrees with itself
    v, f, _ = cone(s)
    assert signed_volume(v, f) == pytest.approx(regular_area * 2.0 / 3.0, rel=1e-13)


@pytest.mark.parametrize("stacks,slices", [(2, 3), (5, 7), (16, 32), (40, 80)])
def test_uv_sphere_volume_closed_form(stacks, slices):
    theta = np.pi * np.arange(stacks + 1) / stacks
    profile = np.stack([np.sin(theta), np.cos(theta)], axis=1)
    profile[0, 0] = profile[-1, 0] = 0.0
    v, f, _ = uv_sphere(stacks, slices)
    assert signed_volume(v, f) == pytest.approx(swept_volume(profile, slices), rel=tol.f64)
    assert signed_volume(v, f) < 4 / 3 * math.pi


@pytest.mark.parametrize("R,r,n,m", [(1.0, 0.25, 32, 16), (2.0, 1.0, 5, 3), (3.0, 0.1, 64, 9)])
def test_torus_volume_closed_form(R, r, n, m):
    expected = n * math.sin(2 * math.pi / n) * R * (m / 2) * r * r * math.sin(2 * math.pi / m)
    v, f, _ = torus(R, r, n, m)
    assert signed_volume(v, f) == pytest.approx(expected, rel=tol.f64)


def test_torus_volume_converges_to_pappus():
    v, f, _ = torus(1.0, 0.25, 256, 128)
    assert signed_volume(v, f) == pytest.approx(2 * math.pi ** 2 * 0.25 ** 2, rel=1e-3)


def test_icosphere_volume_between_inscribed_and_circumscribed_balls():
    exact = 4 / 3 * math.pi
    previous = 0.0
    for k in range(6):
        v, f, _ = icosphere(k)
        cross, area2, _ = face_geometry(v, f)
        n = cross / area2[:, None]
        inradius = np.einsum("ij,ij->i", n, v[f[:, 0]]).min()
        vol = signed_volume(v, f)
        assert exact * inradius ** 3 <= vol < exact
        assert vol > previous                                  # refining only adds volume
        previous = vol
    assert vol == pytest.approx(exact, rel=2e-3)


# ----------------------------------------------------------------------------- orientation
def outward_dot(v, f, centre_of):
    cross, area2, _ = face_geometry(v, f)
    centroid = v[f].mean(axis=1)
    return np.einsum("ij,ij->i", cross / area2[:, None], centroid - centre_of(centroid))


def origin(c):
    return np.zeros_like(c)


def axis_point(c):
    out = np.zeros_like(c)
    out[:, 1] = c[:, 1]
    return out


def tube_centre(R):
    def centre(c):
        rho = np.hypot(c[:, 0], c[:, 2])
        out = np.zeros_like(c)
        out[:, 0], out[:, 2] = R * c[:, 0] / rho, R * c[:, 2] / rho
        return out
    return centre


@pytest.mark.parametrize("name,mesh,centre", [
    ("icosphere", icosphere(3), origin),
    ("uv_sphere", uv_sphere(7, 9), origin),
    ("cube", cube(), origin),
    ("cylinder", cylinder(12), origin),
    ("cone", cone(12), origin),
    ("torus", torus(1.0, 0.3, 24, 12), tube_centre(1.0)),
])
def test_closed_primitives_face_outward_and_are_closed(name, mesh, centre):
    v, f, _ = mesh
    assert (outward_dot(v, f, centre) > 0).all()
    assert closed_merged(v, f)
    assert signed_volume(v, f) > 0


def test_cylinder_sides_radial_and_caps_axial():
    v, f, p = cylinder(10)
    cross, area2, _ = face_geometry(v, f)
    n = cross / area2[:, None]
    side = p < 10
    np.testing.assert_allclose(n[side, 1], 0.0, atol=tol.ulp)
    np.testing.assert_allclose(n[p == 10], [[0, 1, 0]] * 8, atol=tol.ulp)
    np.testing.assert_allclose(n[p == 11], [[0, -1, 0]] * 8, atol=tol.ulp)
    assert (outward_dot(v, f[side], axis_point) > 0).all()


def test_plane_faces_up_and_is_open():
    v, f, _ = plane((2.0, 4.0))
    cross, area2, _ = face_geometry(v, f)
    np.testing.assert_allclose(cross / area2[:, None], [[0, 1, 0], [0, 1, 0]])
    assert area2.sum() / 2 == pytest.approx(8.0)
    assert not closed_merged(v, f)


def test_open_cylinder_and_cone_are_not_closed():
    assert not closed_merged(*cylinder(8, caps=False)[:2])
    assert not closed_merged(*cone(8, cap=False)[:2])


# ----------------------------------------------------------------------------- polygons
def test_polygons_fan_triangulation_keeps_source_polygon():
    verts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]]
    faces = [[0, 1, 2, 3], [1, 4, 5, 2], [0, 1, 3]]
    v, f, p = polygons(verts, faces)
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2], [0, 1, 3]])
    np.testing.assert_array_equal(p, [0, 0, 1, 1, 2])
    assert v.dtype == np.float64 and f.dtype == np.int64


def test_polygons_hexagon_fan():
    ang = np.arange(6) * np.pi / 3
    verts = np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], 1)
    v, f, p = polygons(verts, [list(range(6))])
    assert len(f) == 4 and set(p) == {0}
    _, area2, _ = face_geometry(v, f)
    assert area2.sum() / 2 == pytest.approx(3 * math.sqrt(3) / 2, rel=tol.f64_short)


def test_polygon_problems_flags_nonplanar_and_nonconvex_only():
    verts = [[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0],        # 0-3 square
             [1, 0.5, 0],                                       # 4: reflex point
             [2, 2, 0.5],                                       # 5: lifted corner
             [1, 0, 0]]                                         # 6: on the edge 0-1
    star = [[math.cos(a), math.sin(a), 0.0] for a in np.arange(5) * 4 * np.pi / 5]
    verts = verts + star
    faces = [[0, 1, 2, 3],              # fine
             [0, 6, 1, 2, 3],           # collinear vertex: still convex
             [0, 1, 2, 4],              # non-convex (reflex at 4)
             [0, 1, 5, 3],              # non-planar
             [7, 8, 9, 10, 11],         # pentagram: winds twice
             [0, 1, 2]]                 # triangle
    nonplanar, nonconvex = polygon_problems(verts, faces)
    np.testing.assert_array_equal(nonplanar, [False, False, False, True, False, False])
    np.testing.assert_array_equal(nonconvex, [False, False, True, False, True, False])


def test_polygon_problems_tolerate_typing_precision():
    # 6-digit coordinates of a planar regular pentagon tilted in 3D: planar within typing.
    ang = np.arange(5) * 2 * np.pi / 5
    pts = np.stack([np.cos(ang), np.sin(ang), np.zeros(5)], 1)
    rot = np.array([[1, 0, 0], [0, 0.6, -0.8], [0, 0.8, 0.6]])
    typed = np.round(pts @ rot.T, 6)
    nonplanar, nonconvex = polygon_problems(typed, [list(range(5))])
    assert not nonplanar[0] and not nonconvex[0]
