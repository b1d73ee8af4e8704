"""build_geometry: the whole Geometry contract, mesh files and their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from renderlab.errors import RenderlabError
from renderlab.scene.build import build_geometry, build_geometry_report
from renderlab.scene.geometry import Geometry
from renderlab.scene.normals import signed_volume

from tests.helpers import make_scene, tol

CUBE_VERTS = [[x, y, z] for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)]
CUBE_QUADS = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]]


def check_contract(g: Geometry):
    nv, nf, npoly, nobj = len(g.vertices), len(g.faces), len(g.polygon_normals), len(g.object_names)
    assert g.vertices.shape == (nv, 3) and g.vertices.dtype == np.float64
    assert g.normals.shape == (nv, 3) and g.normals.dtype == np.float64
    assert g.faces.shape == (nf, 3) and g.faces.dtype == np.int32
    assert g.face_normals.shape == (nf, 3) and g.face_normals.dtype == np.float64
    for name in ("face_object", "face_material", "face_polygon"):
        arr = getattr(g, name)
        assert arr.shape == (nf,) and arr.dtype == np.int32, name
    assert g.polygon_centroids.shape == (npoly, 3)
    assert g.object_closed.shape == (nobj,) and g.object_closed.dtype == bool
    assert g.object_smooth.shape == (nobj,) and g.object_smooth.dtype == bool
    for arr in (g.vertices, g.normals, g.face_normals, g.polygon_centroids, g.polygon_normals):
        assert np.isfinite(arr).all()
    if nf:
        assert g.faces.min() >= 0 and g.faces.max() < nv
        np.testing.assert_array_equal(np.unique(g.face_polygon), np.arange(npoly))
        np.testing.assert_allclose(np.linalg.norm(g.face_normals, axis=1), 1.0, atol=tol.f64)
        assert (np.diff(g.face_object) >= 0).all()
    np.testing.assert_allclose(np.linalg.norm(g.normals, axis=1), 1.0, atol=tol.f64)
    assert np.bincount(g.faces.ravel(), minlength=nv).min() > 0     # no unused vertices


def test_multi_object_scene_fills_every_field():
    scene = make_scene([
        {"name": "ball", "shape": {"type": "sphere", "subdivisions": 1}, "material": "red",
         "smooth": True, "transform": {"translate": [0, 1, 0]}},
        {"shape": {"type": "cube"}, "material": "glass", "transform": {"translate": [3, 0, 0]}},
        {"name": "ground", "shape": {"type": "plane", "size": [10, 6]}, "material": "floor"},
        {"shape": {"type": "polygons", "vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
                   "faces": [[0, 1, 2, 3], [0, 2, 1]]}, "material": "red"}],
        materials={"floor": {"kd": 0.6}, "red": {"kd": [0.8, 0.1, 0.1]}, "glass": {"opacity": 0.4}},
    )
    g, warnings = build_geometry_report(scene)
    check_contract(g)
    assert warnings == []
    assert g.material_names == ("floor", "red", "glass")
    assert g.object_names == ("ball", "object1", "ground", "object3")
    np.testing.assert_array_equal(g.object_closed, [True, True, False, False])
    np.testing.assert_array_equal(g.object_smooth, [True, False, False, False])
    counts = np.bincount(g.face_object, minlength=4)
    np.testing.assert_array_equal(counts, [80, 12, 2, 3])
    np.testing.assert_array_equal(np.unique(g.face_material[g.face_object == 0]), [1])
    np.testing.assert_array_equal(np.unique(g.face_material[g.face_object == 1]), [2])
    np.testing.assert_array_equal(np.unique(g.face_material[g.face_object == 2]), [0])
    np.testing.assert_array_equal(g.object_faces(3), [94, 95, 96])
    # Global polygon ids: 80 sphere triangles, 6 cube squares, 1 plane, 2 polygons.
    assert len(g.polygon_normals) == 80 + 6 + 1 + 2
    np.testing.assert_array_equal(g.face_polygon[80:92], 80 + np.repeat(np.arange(6), 2))
    assert set(g.face_polygon[g.face_object == 2]) == {86}
    np.testing.assert_array_equal(g.face_polygon[g.face_object == 3], [87, 87, 88])
    # Cube square centroids at the face centres, normals along the axes.
    cube_c = g.polygon_centroids[80:86] - [3, 0, 0]
    np.testing.assert_allclose(np.abs(cube_c).sum(1), 1.0, atol=tol.ulp)
    np.testing.assert_allclose(g.polygon_normals[80:86], cube_c, atol=tol.ulp)
    np.testing.assert_allclose(g.polygon_centroids[86], [0, 0, 0], atol=tol.ulp)
    np.testing.assert_allclose(g.polygon_normals[86], [0, 1, 0])
    np.testing.assert_allclose(g.polygon_centroids[87], [0.5, 0.5, 0])
    np.testing.assert_allclose(g.polygon_normals[88], [0, 0, -1])
    assert g.degenerate_faces == 0
    assert isinstance(build_geometry(scene), Geometry)


def test_smooth_objects_share_vertices_faceted_split_per_polygon():
    ball = {"shape": {"type": "sphere", "subdivisions": 2}}
    g = build_geometry(make_scene(dict(ball, smooth=True)))
    assert len(g.vertices) == 10 * 16 + 2
    np.testing.assert_allclose(np.linalg.norm(g.vertices, axis=1), 1.0)
    g = build_geometry(make_scene(dict(ball, smooth=False)))
    assert len(g.vertices) == 3 * 320
    np.testing.assert_allclose(g.normals[g.faces], np.repeat(g.face_normals[:, None], 3, 1))
    g = build_geometry(make_scene({"shape": {"type": "cube"}}))
    assert len(g.vertices) == 24
    np.testing.assert_allclose(g.normals[g.faces],
                               np.repeat(g.polygon_normals[g.face_polygon][:, None], 3, 1))
    g = build_geometry(make_scene({"shape": {"type": "cube"}, "smooth": True}))
    assert len(g.vertices) == 8
    np.testing.assert_allclose(g.normals, g.vertices / math.sqrt(3), atol=tol.ulp)


def test_smooth_uv_sphere_welds_the_seam():
    g = build_geometry(make_scene({"shape": {"type": "uv_sphere", "stacks": 6, "slices": 10},
                                   "smooth": True}))
    assert len(g.vertices) == 2 + 5 * 10
    assert g.object_closed[0]
    check_contract(g)


def test_faceted_uv_sphere_quads_carry_one_normal():
    g = build_geometry(make_scene({"shape": {"type": "uv_sphere", "stacks": 4, "slices": 6}}))
    check_contract(g)
    assert len(g.polygon_normals) == 4 * 6
    quads = np.flatnonzero(np.bincount(g.face_polygon) == 2)
    assert len(quads) == 2 * 6
    for q in quads:
        faces = np.flatnonzero(g.face_polygon == q)
        np.testing.assert_allclose(g.face_normals[faces[0]], g.face_normals[faces[1]],
                                   atol=tol.f64_short)                  # band quads are planar


def test_polygon_centroid_area_weighted():
    # Trapezoid with bases b = 4 (y = 0) and a = 2 (y = h = 1): centroid height
    # h (b + 2a) / (3 (a + b)) = 8 / 18 = 4/9, not the vertex mean's 1/2.
    verts = [[0, 0, 0], [4, 0, 0], [3, 1, 0], [1, 1, 0]]
    g = build_geometry(make_scene({"shape": {"type": "polygons", "vertices": verts,
                                             "faces": [[0, 1, 2, 3]]}}))
    np.testing.assert_allclose(g.polygon_centroids[0], [2.0, 4 / 9, 0.0], atol=tol.ulp)


def test_degenerate_faces_and_coincident_vertices_are_dropped_and_counted():
    verts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0],
             [0, 0, 1e-13]]                                     # 7 coincides with 0 (merged)
    faces = [[0, 1, 2, 3, 4],     # 2 and 3 coincide: fan (0,2,3) has zero area
             [0, 5, 6],           # collinear: the polygon vanishes
             [1, 1, 2],           # repeated index
             [7, 1, 2]]           # like [0, 1, 2] once 7 merges with 0
    for smooth in (False, True):
        g, warnings = build_geometry_report(make_scene(
            {"shape": {"type": "polygons", "vertices": verts, "faces": faces}, "smooth": smooth}))
        check_contract(g)
        assert g.degenerate_faces == 3
        assert g.n_faces == 3
        assert len(g.polygon_normals) == 2                      # vanished polygons renumbered
        np.testing.assert_array_equal(g.face_polygon, [0, 0, 1])
        np.testing.assert_allclose(g.face_normals, [[0, 0, 1]] * 3)
        assert any("dropped 3 zero-area triangles" in w for w in warnings)


@pytest.mark.parametrize("smooth", [False, True])
def test_all_degenerate_object_keeps_a_valid_geometry(smooth):
    g, warnings = build_geometry_report(make_scene([
        {"shape": {"type": "polygons", "vertices": [[0, 0, 0], [1, 0, 0], [2, 0, 0]],
                   "faces": [[0, 1, 2]]}, "smooth": smooth},
        {"shape": {"type": "cube"}}]))
    check_contract(g)
    assert g.degenerate_faces == 1 and g.n_faces == 12
    np.testing.assert_array_equal(g.object_closed, [False, True])
    np.testing.assert_array_equal(g.face_polygon, np.repeat(np.arange(6), 2))
    assert any("objects[0]: no triangles with area left" in w for w in warnings)


def test_nonplanar_and_nonconvex_polygons_warn_but_build():
    g, warnings = build_geometry_report(make_scene(
        {"name": "bent", "shape": {"type": "polygons",
                                   "vertices": [[0, 0, 0], [2, 0, 0], [2, 2, 1], [0, 2, 0],
                                                [1, 0.5, 0], [2, 2, 0]],
                                   "faces": [[0, 1, 2, 3], [0, 1, 5, 4]]}}))
    check_contract(g)
    assert g.n_faces == 4
    assert any("objects[0].shape: faces[0] is not planar" in w for w in warnings)
    assert any("faces[1] is not convex" in w for w in warnings)


def test_polygons_cube_closed_and_with_a_face_removed_open():
    g = build_geometry(make_scene({"shape": {"type": "polygons", "vertices": CUBE_VERTS,
                                             "faces": CUBE_QUADS}}))
    assert g.object_closed[0]
    g = build_geometry(make_scene({"shape": {"type": "polygons", "vertices": CUBE_VERTS,
                                             "faces": CUBE_QUADS[1:]}}))
    assert not g.object_closed[0]


def test_open_primitives_and_mirrored_closed_ones():
    g = build_geometry(make_scene([
        {"shape": {"type": "plane"}},
        {"shape": {"type": "cylinder", "caps": False}},
        {"shape": {"type": "cone"}, "transform": {"scale": [1, -1, 1]}},
        {"shape": {"type": "torus"}, "transform": {"scale": [-1, 2, 1]}},
        {"shape": {"type": "uv_sphere"}, "smooth": True, "transform": {"scale": [1, 1, -3]}}]))
    check_contract(g)
    np.testing.assert_array_equal(g.object_closed, [False, False, True, True, True])
    for i in (2, 3, 4):
        f = g.faces[g.face_object == i]
        assert signed_volume(g.vertices, f) > 0


def test_transform_applied_to_positions_normals_and_centroids():
    g = build_geometry(make_scene({"shape": {"type": "plane", "size": [2, 4]},
                                   "transform": {"scale": [1, 1, 0.5],
                                                 "rotate": {"axis": [1, 0, 0], "angle": 90},
                                                 "translate": [0, 0, -5]}}))
    # scale z 0.5 -> z in [-1, 1]; rotate +90 about x: (x, y, z) -> (x, -z, y): normal +y -> +z.
    np.testing.assert_allclose(g.face_normals, [[0, 0, 1]] * 2, atol=tol.ulp)
    np.testing.assert_allclose(g.polygon_centroids, [[0, 0, -5]], atol=tol.ulp)
    np.testing.assert_allclose(np.sort(np.unique(g.vertices[:, 1].round(12))), [-1, 1])


def test_area_weighting_option_reaches_the_vertex_normals():
    obj = {"shape": {"type": "cube"}, "smooth": True}
    g_angle = build_geometry(make_scene(obj))
    g_area = build_geometry(make_scene(dict(obj, normal_weighting="area")))
    np.testing.assert_allclose(g_angle.normals, g_angle.vertices / math.sqrt(3), atol=tol.ulp)
    assert np.abs(g_area.normals - g_angle.normals).max() > 0.05


# ----------------------------------------------------------------------------- mesh files
@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl", ".glb", ".gltf"])
def test_mesh_files_load(tmp_path, suffix):
    box = trimesh.creation.box(extents=[2, 2, 2])
    box.export(tmp_path / f"box{suffix}")
    # faceted: coplanar neighbouring triangles rejoin into the box's 6 square polygons
    for smooth, nverts in ((True, 8), (False, 24)):
        g = build_geometry(make_scene({"shape": {"type": "mesh", "path": f"box{suffix}"},
                                       "smooth": smooth, "transform": {"translate": [0, 5, 0]}}),
                           base_dir=tmp_path)
        check_contract(g)
        assert g.n_faces == 12 and len(g.vertices) == nverts
        assert len(np.unique(g.face_polygon)) == 6
        assert g.object_closed[0]
        assert signed_volume(g.vertices, g.faces) == pytest.approx(8.0)
        np.testing.assert_allclose(g.vertices.mean(0), [0, 5, 0], atol=tol.f64)
        if smooth:
            np.testing.assert_allclose(np.abs(g.normals), 1 / math.sqrt(3), atol=tol.f64)


def test_obj_with_split_vertices_is_smooth_and_closed(tmp_path):
    # Every face has its own three vertices (as exporters write hard edges / UV seams).
    sphere = trimesh.creation.icosphere(subdivisions=2)
    v = sphere.vertices[sphere.faces.ravel()]
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in v]
    lines += [f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}" for i in range(len(sphere.faces))]
    (tmp_path / "split.obj").write_text("\n".join(lines) + "\n")
    g = build_geometry(make_scene({"shape": {"type": "mesh", "path": "split.obj"},
                                   "smooth": True}), base_dir=tmp_path)
    assert len(g.vertices) == len(sphere.vertices)
    assert g.object_closed[0]
    assert (np.einsum("ij,ij->i", g.normals, g.vertices) > 0.99).all()


def test_quad_obj_and_relative_subfolder(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "quad.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    g = build_geometry(make_scene({"shape": {"type": "mesh", "path": "meshes/quad.obj"}}),
                       base_dir=tmp_path)
    assert g.n_faces == 2 and not g.object_closed[0]
    np.testing.assert_allclose(g.face_normals, [[0, 0, 1]] * 2)


def test_inside_out_mesh_is_not_treated_as_closed(tmp_path):
    box = trimesh.creation.box()
    box.faces = box.faces[:, ::-1]
    box.export(tmp_path / "inverted.ply")
    g, warnings = build_geometry_report(make_scene({"shape": {"type": "mesh",
                                                              "path": "inverted.ply"}}),
                                        base_dir=tmp_path)
    assert not g.object_closed[0]
    assert any("inside out" in w for w in warnings)


def test_mesh_with_one_face_removed_is_open(tmp_path):
    box = trimesh.creation.box()
    trimesh.Trimesh(box.vertices, box.faces[1:], process=False).export(tmp_path / "open.stl")
    g = build_geometry(make_scene({"shape": {"type": "mesh", "path": "open.stl"}}),
                       base_dir=tmp_path)
    assert g.n_faces == 11 and not g.object_closed[0]


def mesh_error(tmp_path, path, **extra):
    scene = make_scene([{"shape": {"type": "cube"}},
                        {"name": "bunny", "shape": {"type": "mesh", "path": path}, **extra}])
    with pytest.raises(RenderlabError) as info:
        build_geometry(scene, base_dir=tmp_path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("objects[1].shape.path: ")
    return msg


def test_missing_mesh_file(tmp_path):
    msg = mesh_error(tmp_path, "meshes/bunny.obj")
    assert str((tmp_path / "meshes" / "bunny.obj").resolve()) in msg
    assert "no such file" in msg and "fix the path" in msg


def test_empty_and_faceless_mesh_files(tmp_path):
    (tmp_path / "points.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    assert "no triangles" in mesh_error(tmp_path, "points.obj")
    (tmp_path / "empty.stl").write_bytes(b"")
    assert "no triangles" in mesh_error(tmp_path, "empty.stl")


def test_corrupt_unsupported_and_folder_mesh_paths(tmp_path):
    (tmp_path / "broken.ply").write_text("this is not a ply file")
    msg = mesh_error(tmp_path, "broken.ply")
    assert "cannot read the PLY file" in msg and str(tmp_path / "broken.ply") in msg
    (tmp_path / "model.blend").write_text("x")
    assert "unsupported mesh format '.blend'" in mesh_error(tmp_path, "model.blend")
    (tmp_path / "dir.obj").mkdir()
    assert "folder" in mesh_error(tmp_path, "dir.obj")


def test_bad_index_and_nan_mesh_files(tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    assert "bad.obj" in mesh_error(tmp_path, "bad.obj")
    (tmp_path / "nan.obj").write_text("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert "NaN or infinite" in mesh_error(tmp_path, "nan.obj")


def test_big_icosphere_scene_builds():
    g = build_geometry(make_scene([{"shape": {"type": "sphere", "subdivisions": 6},
                                    "smooth": True},
                                   {"shape": {"type": "sphere", "subdivisions": 6}}]))
    check_contract(g)
    assert g.n_faces == 2 * 20 * 4 ** 6
    assert g.object_closed.all()
