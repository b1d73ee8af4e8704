"""1x1, 1xN, Nx1 and 4096x4096 images. The tiny ones under every method, against the
float64 ray caster; 4096x4096 with the depth buffer only, and only under ``make stress``
(its buffers are ~0.7 GB): where all 16 pixels of a 4x4 block see one triangle, the
1024x1024 render's pixel at the block's centre (inside the convex hull of those 16
centres, so inside that triangle) sees it too; the covered fractions agree within the
silhouette's pixel width.
"""

from __future__ import annotations

import numpy as np
import pytest

import renderlab
from tests.stress.common import (DEPTH_METHODS, SHADE, STRESS, assert_finite, measure,
                                 oracle_mismatch, render_every_method, scene, with_render)

OBJECTS = [{"shape": {"type": "sphere", "subdivisions": 2}, "material": "m", "smooth": True},
           {"shape": {"type": "cube"}, "material": "m",
            "transform": {"scale": 0.5, "translate": [0.7, 0.4, 0.6]}}]


@pytest.mark.parametrize("size", [(1, 1), (1, 7), (9, 1)], ids=["1x1", "1x7", "9x1"])
def test_tiny_images_every_method(size):
    w, h = size
    sc = scene(OBJECTS, width=w, height=h,
               camera={"type": "perspective", "origin": [0.05, 0.02, 5], "target": [0, 0, 0],
                       "fov": 30})
    results = render_every_method(sc)
    for m, r in results.items():
        assert r.image.shape == (h, w, 3)
        assert_finite(r)
        if m in DEPTH_METHODS:
            assert oracle_mismatch(r) == 0, m
            assert np.array_equal(r.object_id, results["zbuffer"].object_id), m
    for shading in SHADE:
        assert_finite(renderlab.render(with_render(sc, shading=shading)))


@pytest.mark.skipif(not STRESS, reason="4096x4096: make stress only (~0.7 GB, seconds)")
def test_4096_depth_buffer():
    cam = {"type": "perspective", "origin": [0.3, 0.2, 5], "target": [0, 0, 0], "fov": 35}
    big = renderlab.render(scene(OBJECTS, width=4096, height=4096, camera=cam))
    small = renderlab.render(scene(OBJECTS, width=1024, height=1024, camera=cam))
    assert_finite(big)
    blocks = big.fragments.prim[..., 0].reshape(1024, 4, 1024, 4).transpose(0, 2, 1, 3)
    blocks = blocks.reshape(1024, 1024, 16)
    uniform = (blocks == blocks[..., :1]).all(axis=-1)
    differ = int(np.count_nonzero(uniform & (blocks[..., 0] != small.fragments.prim[..., 0])))
    cov_big = float((big.object_id >= 0).mean())
    cov_small = float((small.object_id >= 0).mean())
    measure("4096x4096 zbuffer", f"{int(uniform.sum())} uniform 4x4 blocks, {differ} whose "
                                 f"1024^2 pixel sees another triangle; coverage "
                                 f"{cov_big:.5f} vs {cov_small:.5f}")
    assert differ == 0
    assert abs(cov_big - cov_small) < 4.0 / 1024
