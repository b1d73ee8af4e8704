"""Corners whose vertex normal points against their face get their own vertex.

Closed forms: two triangles of opposite winding sharing an edge (coplanar: the sum cancels
and the largest-face fallback picks the first face; folded: the area-weighted sum is known
by hand), the both-windings square (corners of one vertex with one new normal share one
new vertex). And the build's side: primitives whose normals all agree with their faces
build bit for bit as with the split switched off; a mesh wound both ways is warned.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderlab.scene import build
from renderlab.scene.build import build_geometry_report
from renderlab.scene.normals import face_geometry, split_against_face, vertex_normals
from tests.helpers import make_scene


def _split(v, f, weighting):
    v, f = np.asarray(v, float), np.asarray(f, np.int64)
    n = vertex_normals(v, f, weighting)
    return n, split_against_face(v, f, n, weighting)


@pytest.mark.parametrize("weighting", ["angle", "area"])
def test_coplanar_opposite_windings_sharing_an_edge(weighting):
    # A = (0, 1, 2) faces +z; B = (1, 2, 3) faces -z; equal areas and equal angles at the
    # shared vertices 1 and 2, so their sums cancel and the first face (A, +z) wins there.
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    f = [[0, 1, 2], [1, 2, 3]]
    n, (source, new_n, faces, split) = _split(v, f, weighting)
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, -1]])
    assert split == 2
    np.testing.assert_array_equal(source, [1, 2])               # copies of 1 and 2
    np.testing.assert_array_equal(new_n, [[0, 0, -1]] * 2)      # B alone on its side
    np.testing.assert_array_equal(faces, [[0, 1, 2], [4, 5, 3]])


def test_folded_opposite_windings_area_weighted_by_hand():
    # A = (0, 1, 2) with v0 = (-2, -2, 0): cross (0, 0, 12). B = (1, 2, 3), v3 lifted to
    # z = 1: cross (2, 2, -4). Area-weighted sum at 1 and 2 = cross_A + cross_B = (2, 2, 8):
    # N = (1, 1, 4) / sqrt 18, N . cross_B = 2 + 2 - 16 < 0: B's corners there are split, to
    # n_B = (1, 1, -2) / sqrt 6 (A is not on B's side: n_A . n_B < 0). A's corners agree
    # (N . n_A > 0), vertex 3 is B's alone.
    v = [[-2, -2, 0], [2, 0, 0], [0, 2, 0], [2, 2, 1]]
    f = [[0, 1, 2], [1, 2, 3]]
    n, (source, new_n, faces, split) = _split(v, f, "area")
    s6 = math.sqrt(6.0)
    s18 = math.sqrt(18.0)
    np.testing.assert_allclose(n[1:3], [[1 / s18, 1 / s18, 4 / s18]] * 2, rtol=1e-15)
    assert split == 2
    np.testing.assert_array_equal(source, [1, 2])
    np.testing.assert_allclose(new_n, [[1 / s6, 1 / s6, -2 / s6]] * 2, rtol=1e-15)
    np.testing.assert_array_equal(faces, [[0, 1, 2], [4, 5, 3]])
    # Every corner now agrees with its face.
    allv = np.vstack([n, new_n])
    fn = face_geometry(np.asarray(v, float), np.asarray(f))[0]
    fn = fn / np.linalg.norm(fn, axis=1)[:, None]
    assert (np.einsum("mkc,mc->mk", allv[faces], fn) > 0).all()


def test_both_windings_square_shares_new_vertices():
    # Two +z triangles and the same two reversed (-z): every sum cancels, the +z faces win
    # (first), and the -z faces' corners of one vertex share one new -z vertex.
    v = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    f = [[0, 1, 2], [0, 2, 3], [2, 1, 0], [3, 2, 0]]
    n, (source, new_n, faces, split) = _split(v, f, "angle")
    np.testing.assert_array_equal(n, [[0, 0, 1]] * 4)
    assert split == 6
    np.testing.assert_array_equal(source, [2, 1, 0, 3])          # in corner order
    np.testing.assert_array_equal(new_n, [[0, 0, -1]] * 4)
    np.testing.assert_array_equal(faces, [[0, 1, 2], [0, 2, 3], [4, 5, 6], [7, 4, 6]])


def test_agreeing_normals_return_the_faces_unchanged():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]])
    f = np.array([[0, 1, 2], [1, 3, 2]], np.int64)
    source, new_n, faces, split = split_against_face(v, f, vertex_normals(v, f))
    assert split == 0 and len(source) == 0 and new_n.shape == (0, 3)
    assert faces is f
    with pytest.raises(ValueError, match="weighting"):
        split_against_face(v, f, vertex_normals(v, f), "uniform")


def _no_split(vertices, faces, normals, weighting="angle", cross=None, area2=None, tol=0):
    return np.zeros(0, np.int64), np.zeros((0, 3)), faces, 0


#: Their smooth vertex normals agree with every face (the area-weighted cone does not: see
#: test_area_weighted_cone_rim_is_split).
SHAPES = [{"type": "sphere", "subdivisions": 3}, {"type": "uv_sphere"}, {"type": "cube"},
          {"type": "cylinder"}, {"type": "cone"}, {"type": "torus"},
          {"type": "plane"}]


@pytest.mark.parametrize("weighting", ["angle", "area"])
def test_agreeing_primitives_build_bit_for_bit_as_without_the_split(weighting, monkeypatch):
    shapes = [s for s in SHAPES if weighting == "angle" or s["type"] != "cone"]
    sc = make_scene([{"shape": s, "smooth": True, "normal_weighting": weighting,
                      "transform": {"rotate": {"axis": [1, 2, 3], "angle": 10 + 20 * i},
                                    "scale": [1, 2, 0.5]}}
                     for i, s in enumerate(shapes)])
    new, warn_new = build_geometry_report(sc, cache=False)
    monkeypatch.setattr(build, "split_against_face", _no_split)
    old, warn_old = build_geometry_report(sc, cache=False)
    assert warn_new == warn_old
    for name in ("vertices", "normals", "faces", "face_normals", "polygon_normals"):
        a, b = getattr(new, name), getattr(old, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name


def test_both_windings_build_is_split_and_warned(monkeypatch):
    v = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    sheet = {"shape": {"type": "polygons", "vertices": v,
                       "faces": [[0, 1, 2], [0, 2, 3], [2, 1, 0], [3, 2, 0]]}, "smooth": True}
    geometry, warnings = build_geometry_report(make_scene([sheet]), cache=False)
    assert any("6 corners had a vertex normal against their face" in w
               and "4 new vertices" in w for w in warnings), warnings
    assert len(geometry.vertices) == 8
    corner_n = geometry.normals[geometry.faces]                 # (m, 3, 3)
    assert (np.einsum("mkc,mc->mk", corner_n, geometry.face_normals) > 0).all()
    # Flat-only scenes compute no vertex normals, so nothing is split.
    geometry, warnings = build_geometry_report(make_scene([sheet]), cache=False,
                                               vertex_normals=False)
    assert len(geometry.vertices) == 4 and not any("against" in w for w in warnings)


def test_area_weighted_cone_rim_is_split():
    """Area weighting lets the large cap fan outweigh the side at the rim (and the reverse
    at some rim vertices), so rim normals point against the side or the cap there: split,
    the cap corners to the cap's normal, the side corners to the side's smooth normal."""
    cone = {"shape": {"type": "cone"}, "smooth": True, "normal_weighting": "area"}
    g, warnings = build_geometry_report(make_scene([cone]), cache=False)
    assert any("had a vertex normal against their face" in w for w in warnings), warnings
    corner_n = g.normals[g.faces]
    assert (np.einsum("mkc,mc->mk", corner_n, g.face_normals) > 0).all()
    # Where a rim normal pointed against the side (the cap outweighs it), the cap keeps it
    # and the side corners get a new one; where against the cap, the cap corners get the
    # cap's normal: the cap fan alone is on its side.
    cap = np.abs(g.face_normals[:, 1] + 1) < 1e-12                # faces facing -y
    _, first = np.unique(g.vertices, axis=0, return_index=True)
    new_vertex = np.ones(len(g.vertices), bool)
    new_vertex[first] = False                 # the split's copies (appended after originals)
    on_cap = new_vertex[g.faces[cap]]
    assert on_cap.any() and new_vertex[g.faces[~cap]].any()
    np.testing.assert_allclose(corner_n[cap][on_cap], [[0, -1, 0]] * int(on_cap.sum()),
                               atol=1e-12)
    _, warnings = build_geometry_report(make_scene([dict(cone, normal_weighting="angle")]),
                                        cache=False)
    assert not any("against" in w for w in warnings)
