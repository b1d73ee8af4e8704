"""Every visibility method through the whole pipeline gives the depth buffer's image on
opaque scenes; the A-buffer composites transparency; the plan says which ran."""

from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict
from renderlab.registry import VISIBILITY
from tests.helpers import tol

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))

# every method meant to find the visible surface: backface_only (culling alone) is wrong by
# design on concave scenes, and the depth buffer is the yardstick
METHODS = [n for n in VISIBILITY.names()
           if n != "zbuffer" and "culling" not in VISIBILITY[n].needs]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_method_matches_depth_buffer_image(path, method):
    small = ["image.width=64", "image.height=48"]
    z = renderlab.render(renderlab.load_scene(path, small + ["render.visibility=zbuffer"]))
    m = renderlab.render(renderlab.load_scene(path, small + [f"render.visibility={method}"]))
    if method == "abuffer" and z.plan.samples == 1:  # opaque at 1 sample: the depth buffer
        assert m.stats["visibility"]["method"] == "zbuffer"
        m = renderlab.render(renderlab.load_scene(path, small + ["render.visibility=abuffer",
                                                                 "render.samples=4"]))
        z = renderlab.render(renderlab.load_scene(path, small + ["render.visibility=zbuffer",
                                                                 "render.samples=4"]))
    assert m.stats["visibility"]["method"] == method
    same = m.fragments.prim == z.fragments.prim
    assert same.mean() == 1.0, f"{method}: {(~same).sum()} samples differ"
    np.testing.assert_allclose(m.image, z.image, rtol=tol.shade, atol=tol.f32)


def test_abuffer_transparent_quad_over_opaque_through_pipeline():
    scene = scene_from_dict({
        "image": {"width": 16, "height": 16, "background": [0, 0, 0]},
        "camera": {"type": "orthographic", "origin": [0, 0, 5], "target": [0, 0, 0],
                   "height": 2},
        "materials": {"glass": {"kd": [1, 0, 0], "ka": [1, 0, 0], "opacity": 0.4},
                      "wall": {"kd": [0, 0, 1], "ka": [0, 0, 1]}},
        "objects": [
            {"shape": {"type": "polygons", "vertices": [[-3, -3, 1], [3, -3, 1], [3, 3, 1], [-3, 3, 1]],
                       "faces": [[0, 1, 2, 3]]}, "material": "glass"},
            {"shape": {"type": "polygons", "vertices": [[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]],
                       "faces": [[0, 1, 2, 3]]}, "material": "wall"}],
        "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "abuffer", "shading": "flat"},
    })
    result = renderlab.render(scene)
    np.testing.assert_allclose(result.image[..., 0], 0.4, rtol=tol.f32)
    np.testing.assert_allclose(result.image[..., 2], 0.6, rtol=tol.f32)
    np.testing.assert_allclose(result.alpha, 1.0, rtol=tol.f32)


def _interpenetrating(**render):
    return scene_from_dict({
        "image": {"width": 48, "height": 32},
        "camera": {"type": "orthographic", "origin": [0, 0, 5], "target": [0, 0, 0], "height": 2},
        "materials": {"a": {"kd": [1, 0, 0]}, "b": {"kd": [0, 0, 1]}},
        "objects": [
            {"shape": {"type": "polygons", "vertices": [[-1.5, -0.8, -0.5], [1.5, -0.8, 0.5], [0, 0.9, 0]],
                       "faces": [[0, 1, 2]]}, "material": "a"},
            {"shape": {"type": "polygons", "vertices": [[-1.5, -0.6, 0.5], [1.5, -0.6, -0.5], [0, 0.8, 0]],
                       "faces": [[0, 1, 2]]}, "material": "b"}],
        "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "depth_sort", "backface_culling": "off", **render},
    })


def test_depth_sort_split_option_reaches_the_method():
    z = renderlab.render(_interpenetrating(visibility="zbuffer"))
    split = renderlab.render(_interpenetrating())
    naive = renderlab.render(_interpenetrating(depth_sort={"split": False}))
    assert split.stats["visibility"]["splits"] > 0
    assert np.array_equal(split.fragments.prim, z.fragments.prim)
    wrong = (naive.fragments.prim != z.fragments.prim).sum()
    assert wrong > 50, "the naive painter's must get the interpenetration wrong"


def _glass_sphere(**extra):
    data = {
        "image": {"width": 48, "height": 48},
        "camera": {"origin": [0, 0, 4], "target": [0, 0, 0], "fov": 40},
        "materials": {"glass": {"kd": [0.2, 0.4, 0.9], "opacity": 0.4}},
        "objects": [{"shape": {"type": "sphere", "subdivisions": 2}, "material": "glass"}],
        "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "abuffer"},
    }
    data.update(extra)
    return scene_from_dict(data)


def test_auto_culling_keeps_the_far_side_of_transparent_closed_objects():
    auto = renderlab.render(_glass_sphere())
    assert auto.stats["faces_culled"] == 0
    off = renderlab.render(_glass_sphere(render={"visibility": "abuffer",
                                                 "backface_culling": "off"}))
    np.testing.assert_array_equal(auto.image, off.image)
    centre = auto.image[24, 24, 2]
    assert centre == pytest.approx(0.9 * (1 - 0.6 ** 2), rel=tol.shade)  # two layers of 0.4


def test_auto_culling_spares_a_mesh_opened_by_the_near_plane():
    cam = {"origin": [0, 0, 1.2], "target": [0, 0, 0], "fov": 60, "near": 0.5}
    scene = scene_from_dict({
        "image": {"width": 32, "height": 32}, "camera": cam,
        "materials": {"m": {"kd": 0.5}},
        "objects": [{"shape": {"type": "sphere", "subdivisions": 3}, "material": "m"}],
        "lights": [{"type": "ambient", "intensity": 1.0}]})
    result = renderlab.render(scene)
    assert result.stats["faces_culled"] == 0
    assert (result.object_id >= 0).all()  # the inside of the cut sphere fills the view
