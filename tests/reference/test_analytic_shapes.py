"""kind: analytic: Mitsuba's exact shapes, placed with each object's transform."""

import numpy as np
import pytest

from renderlab.reference.render import render_job
from renderlab.scene.camera import camera_from_config
from renderlab.scene.transform import rotation_matrix

from tests.helpers import make_geometry, make_scene, pixel_rays, plane_hits

CAM = {"type": "perspective", "origin": [0.5, 2.5, 5.0], "target": [0, 0.3, 0], "fov": 45}
ROT_PLANE = {"axis": [1, 0, 0.5], "angle": 25}


def _placeholder_geometry(n):
    """One small triangle per object (read only where an object falls back to the mesh)."""
    tri = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], float) + [0, -50, 0]
    return make_geometry([(tri, [[0, 1, 2]], False, None, "m") for _ in range(n)])


def _render(objects, w=48, h=36):
    scene = make_scene(objects, {"m": {}}, [], CAM, w, h, reference={"kind": "analytic"})
    cam = camera_from_config(scene.camera, w, h)
    arrays, info = render_job(scene, _placeholder_geometry(len(objects)), pixel_centres=True)
    return cam, arrays, info


def test_sphere_is_exact():
    c, r = np.array([0.3, 0.5, -0.2]), 0.8
    cam, arrays, info = _render([{"shape": {"type": "sphere", "subdivisions": 1}, "material": "m",
                                  "smooth": True,
                                  "transform": {"scale": r, "translate": c.tolist(),
                                                "rotate": {"axis": [0, 1, 1], "angle": 40}}}])
    assert info["analytic_objects"] == [0]
    o, d = pixel_rays(cam)
    oc = o - c
    b = np.sum(oc * d, -1)
    disc = b * b - (np.sum(oc * oc, -1) - r * r)
    want = disc > 0
    hit = arrays["object_id"] == 0
    # pixel centres grazing the silhouette may go either way in float32
    assert np.sum(hit != want) <= 2 and want.sum() > 100
    p = arrays["position"][hit].astype(float)
    np.testing.assert_allclose(np.linalg.norm(p - c, axis=1), r, rtol=1e-5)
    np.testing.assert_allclose(arrays["normal"][hit], (p - c) / r, atol=1e-4)


def test_rectangle_plane_with_rotation_and_scale():
    s = np.array([1.5, 1.0, 0.7])
    t = np.array([0.2, 0.1, -0.3])
    obj = {"shape": {"type": "plane", "size": [2.0, 3.0]}, "material": "m",
           "transform": {"scale": s.tolist(), "rotate": ROT_PLANE, "translate": t.tolist()}}
    cam, arrays, info = _render([obj])
    assert info["analytic_objects"] == [0]
    r = rotation_matrix(ROT_PLANE["axis"], ROT_PLANE["angle"])
    # canonical plane: xz, +-size/2 -> world axes r e_x (half 1.5*1.0), r e_z (half 0.7*1.5)
    ex, ez, n = r @ [1.0, 0, 0], r @ [0, 0, 1.0], r @ [0, 1.0, 0]
    p, want = plane_hits(cam, t, n)
    rel = p - t
    want &= (np.abs(rel @ ex) <= 1.0 * s[0]) & (np.abs(rel @ ez) <= 1.5 * s[2])
    hit = arrays["object_id"] == 0
    assert np.sum(hit != want) <= 2 and want.sum() > 100
    np.testing.assert_allclose(arrays["geo_normal"][hit], np.broadcast_to(n, (hit.sum(), 3)),
                               atol=1e-5)


def test_cylinder_with_caps():
    obj = {"shape": {"type": "cylinder", "segments": 8}, "material": "m",
           "transform": {"scale": [0.6, 0.9, 0.6], "rotate": {"axis": [0, 0, 1], "angle": 30},
                         "translate": [0, 0.4, 0]}}
    cam, arrays, info = _render([obj])
    assert info["analytic_objects"] == [0]
    hit = arrays["object_id"] == 0
    assert hit.sum() > 100
    r = rotation_matrix([0, 0, 1], 30)
    axis = r @ [0, 1.0, 0]
    rel = arrays["position"][hit].astype(float) - [0, 0.4, 0]
    along = rel @ axis
    radial = np.linalg.norm(rel - along[:, None] * axis, axis=1)
    side = np.abs(np.abs(along) - 0.9) > 1e-4
    np.testing.assert_allclose(radial[side], 0.6, rtol=1e-4)
    assert np.all(np.abs(along) <= 0.9 + 1e-4) and np.all(radial <= 0.6 + 1e-4)
    assert (~side).sum() > 5  # the top cap is in view (camera above)


def test_shapes_without_exact_form_fall_back_to_the_mesh():
    objs = [{"shape": {"type": "sphere"}, "material": "m",
             "transform": {"scale": [1.0, 0.5, 1.0]}},                  # an ellipsoid
            {"shape": {"type": "torus"}, "material": "m"},
            {"shape": {"type": "cube"}, "material": "m", "transform": {"scale": 0.3}}]
    _, _, info = _render(objs, 16, 12)
    assert info["mesh_objects"] == [0, 1] and info["analytic_objects"] == [2]


def test_analytic_matches_tessellation_for_flat_shapes(tmp_path):
    build = pytest.importorskip("renderlab.scene.build")
    objs = [{"shape": {"type": "plane", "size": [3, 2]}, "material": "m",
             "transform": {"rotate": ROT_PLANE, "translate": [0, -0.2, 0]}},
            {"shape": {"type": "cube"}, "material": "m",
             "transform": {"scale": 0.5, "rotate": {"axis": [0, 1, 0], "angle": 20},
                           "translate": [0.2, 0.5, 0]}}]
    scene = make_scene(objs, {"m": {}}, [], CAM, 48, 36)
    geo = build.build_geometry(scene, tmp_path)
    a, _ = render_job(scene, geo, pixel_centres=True)
    b, info = render_job(scene, geo, kind="analytic", pixel_centres=True)
    assert info["analytic_objects"] == [0, 1]
    assert np.mean(a["object_id"] != b["object_id"]) < 0.01
    both = (a["object_id"] >= 0) & (a["object_id"] == b["object_id"])
    np.testing.assert_allclose(a["depth"][both], b["depth"][both], rtol=1e-4)
