"""Every visibility method through the whole pipeline gives the depth buffer's image on
opaque scenes; the A-buffer composites transparency; the plan says which ran."""

from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
METHODS = ["scanline", "depth_sort", "area_subdivision", "abuffer"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_method_matches_depth_buffer_image(path, method):
    small = ["image.width=64", "image.height=48"]
    z = renderlab.render(renderlab.load_scene(path, small + ["render.visibility=zbuffer"]))
    m = renderlab.render(renderlab.load_scene(path, small + [f"render.visibility={method}"]))
    same = m.fragments.prim == z.fragments.prim
    assert same.mean() == 1.0, f"{method}: {(~same).sum()} samples differ"
    np.testing.assert_allclose(m.image, z.image, rtol=1e-5, atol=1e-6)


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
    np.testing.assert_allclose(result.image[..., 0], 0.4, rtol=1e-6)
    np.testing.assert_allclose(result.image[..., 2], 0.6, rtol=1e-6)
    np.testing.assert_allclose(result.alpha, 1.0, rtol=1e-6)


def test_depth_sort_split_option_reaches_the_method():
    path = ROOT / "configs/concave-torus.yaml"
    a = renderlab.render(renderlab.load_scene(path, ["render.visibility=depth_sort"]))
    b = renderlab.render(renderlab.load_scene(path, ["render.visibility=depth_sort",
                                                     "render.depth_sort.split=false"]))
    assert a.stats["visibility"]["split"] is True and b.stats["visibility"]["split"] is False
