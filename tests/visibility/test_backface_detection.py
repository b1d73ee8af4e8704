"""Back-face detection: the course's worked numericals and the mesh-wide sign test."""

import numpy as np
import pytest

from renderlab.visibility.backface import classify, front_facing, view_dot_normal
from tests.helpers import box, look_at, mesh, pixel_ortho, tol

A, E, D, P = (np.array(p, float) for p in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [5, 5, 5]))


def test_course_face_AED_is_visible_from_P():
    n = np.cross(E - A, D - A)                       # N = AE x AD
    assert n.tolist() == [1, 1, 1]
    v = A - P                                        # V = PA, from the observer to A
    assert v.tolist() == [-4, -5, -5]
    assert float(v @ n) == -14
    assert classify(n, v) == "front"


def test_course_n1_front_n2_back():
    v = (-1, 0, -1)
    assert np.dot((2, 1, 2), v) == -4 and classify((2, 1, 2), v) == "front"
    assert np.dot((-3, 1, -2), v) == 5 and classify((-3, 1, -2), v) == "back"


def test_edge_on_and_zero_normal():
    assert classify((0, 1, 0), (1, 0, 0)) == "edge-on"
    assert classify((0, 0, 0), (1, 2, 3)) == "edge-on"
    assert classify((0, 1, 0), (1, -1e-3, 0)) == "front"


def test_front_facing_face_AED_from_P_matches_course():
    g = mesh([A, E, D], [[0, 1, 2]])        # renderlab CCW order = course's AED
    cam = look_at(P, (0, 0, 0))
    vn = view_dot_normal(g, cam)
    # face_normals are unit: V.N = -14 / sqrt(3)
    assert vn[0, 0] == pytest.approx(-14 / np.sqrt(3), rel=tol.f64)
    assert front_facing(g, cam).tolist() == [True]
    g_rev = mesh([A, E, D], [[0, 2, 1]])    # same face wound the other way
    assert front_facing(g_rev, cam).tolist() == [False]


def _cube():
    return mesh(*box((-1, -1, -1), (1, 1, 1)))       # faces wound outward


def test_cube_front_faces_perspective_and_orthographic():
    g = _cube()
    n = g.face_normals
    eye = np.array([4.0, 0.5, 0.0])
    # perspective: V from the eye to a vertex; only the +x face is turned towards the eye
    ff = front_facing(g, look_at(eye, (0, 0, 0)))
    assert np.all(ff == (n[:, 0] > 0.5)) and ff.sum() == 2
    # orthographic: one V = forward ~ (-4, -0.5, 0) for every face: +x and +y are front,
    # +-z edge-on (V.N = 0, kept)
    ff = front_facing(g, look_at(eye, (0, 0, 0), kind="orthographic"))
    assert np.all(ff == ((n[:, 0] > 0.5) | (n[:, 1] > 0.5) | (n[:, 2] != 0))) and ff.sum() == 8
    # axis-aligned orthographic view: the four side faces are edge-on, kept
    ff = front_facing(g, look_at((4.0, 0, 0), (0, 0, 0), kind="orthographic"))
    assert np.all(ff == (n[:, 0] > -0.5)) and ff.sum() == 10


def test_perspective_vs_orthographic_differ_off_axis():
    # a face whose plane passes between the eye and the view direction: seen in
    # perspective (V from the eye to the vertex) but edge-on-to-back in orthographic
    g = mesh([[0, 0, 0], [0, 1, 0], [0, 0, -1]], [[0, 1, 2]])   # normal -x
    n = g.face_normals[0]
    assert n.tolist() == [-1, 0, 0]
    persp = look_at((-1.0, 0.0, 5.0), (-1.0, 0.0, 0.0))   # looking down -z, eye left of it
    ortho = look_at((-1.0, 0.0, 5.0), (-1.0, 0.0, 0.0), kind="orthographic")
    assert front_facing(g, persp).tolist() == [True]      # V = (1, 0, -5): V.N = -1
    assert front_facing(g, ortho).tolist() == [True]      # V = (0, 0, -1): V.N = 0, kept


def test_pixel_ortho_uses_forward():
    g = mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])   # normal +z: facing
    cam = pixel_ortho(8, 8)
    assert front_facing(g, cam).tolist() == [True]
    g2 = mesh([[0, 0, 0], [0, 1, 0], [1, 0, 0]], [[0, 1, 2]])
    assert front_facing(g2, cam).tolist() == [False]


def test_empty():
    g = mesh(np.zeros((0, 3)), np.zeros((0, 3), int))
    assert front_facing(g, pixel_ortho(4, 4)).shape == (0,)
