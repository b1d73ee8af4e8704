"""Every example scene in configs/ validates and renders (at a small size)."""

from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import validate_files

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
BENCH = sorted((ROOT / "configs/bench").glob("*.yaml"))


def test_configs_exist():
    names = {p.stem for p in CONFIGS}
    assert {"backface-numerical", "depth-buffer-s1-s2", "spheres-shading", "concave-torus",
            "mesh-file", "coloured-lights"} <= names


@pytest.mark.parametrize("path", CONFIGS + BENCH, ids=lambda p: p.name)
def test_config_validates(path):
    assert validate_files([path]) == []


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_config_renders_small(path):
    scene = renderlab.load_scene(path, ["image.width=64", "image.height=48"])
    result = renderlab.render(scene)
    assert result.image.shape == (48, 64, 3)
    assert np.isfinite(result.image).all()
    assert (result.image >= 0).all()
    # something is visible and something is lit: a scene that renders black is broken
    assert (result.object_id >= 0).any()
    assert result.image[result.object_id >= 0].max() > 0.05
    steps = {s.stage for s in result.plan.steps}
    assert {"geometry", "visibility", "shading"} <= steps


def test_backface_numerical_scene_shows_only_face_AED():
    scene = renderlab.load_scene(ROOT / "configs/backface-numerical.yaml")
    result = renderlab.render(scene)
    visible = np.unique(result.fragments.prim[result.fragments.prim >= 0])
    polys = np.unique(result.geometry.face_polygon[visible])
    # AED is the first polygon of the object; the other three face away from P(5,5,5)
    assert polys.tolist() == [result.geometry.face_polygon[0]]
    assert result.stats["faces_culled"] == 3


def test_depth_buffer_s1_wins_in_overlap():
    scene = renderlab.load_scene(ROOT / "configs/depth-buffer-s1-s2.yaml")
    result = renderlab.render(scene)
    names = result.geometry.object_names
    s1, s2 = names.index("S1"), names.index("S2")
    cam = result.camera
    # overlap x in [-0.5, 0.5], y in [-0.8, 0.8]; pixel (x, y) -> world via the ortho frame
    h, w = result.object_id.shape
    xs = ((np.arange(w) + 0.5) / w * 2 - 1) * cam.half_width
    ys = (1 - (np.arange(h) + 0.5) / h * 2) * cam.half_height
    X, Y = np.meshgrid(xs, ys)
    in_s1 = (X > -1.5) & (X < 0.5) & (np.abs(Y) < 0.8)
    in_s2 = (X > -0.5) & (X < 1.5) & (np.abs(Y) < 1.0)
    expect = np.where(in_s1, s1, np.where(in_s2, s2, -1))
    assert np.array_equal(result.object_id, expect)
    assert ((expect == s1) & in_s2).sum() > 1000  # the overlap is really there


def test_concave_torus_backface_only_differs_from_zbuffer():
    path = ROOT / "configs/concave-torus.yaml"
    only = renderlab.render(renderlab.load_scene(path))
    zbuf = renderlab.render(renderlab.load_scene(path, ["render.visibility=zbuffer"]))
    fo, fz = only.fragments.prim[..., 0], zbuf.fragments.prim[..., 0]
    assert np.array_equal(fo >= 0, fz >= 0)  # same silhouette
    wrong = np.mean(fo[fz >= 0] != fz[fz >= 0])
    assert wrong > 0.01, "culling alone should fail on the concave ring"
    # where backface_only shows a different face, that face is farther than the z-buffer's
    d_only, d_z = only.depth, zbuf.depth
    diff = (fo != fz) & (fz >= 0)
    assert np.all(d_only[diff] >= d_z[diff] - 1e-4)
