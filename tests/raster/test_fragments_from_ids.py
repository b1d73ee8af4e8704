"""fragments_from_ids: its per-triangle set-up rows give the per-sample set-up's bits."""

import numpy as np
import pytest

from renderlab._tiny_scene import tiny_scene
from renderlab.config.loader import scene_dir, scene_from_dict
from renderlab.raster import triangles as T
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config


def _tris(samples, w, h):
    scene = scene_from_dict(tiny_scene(samples=samples, width=w, height=h))
    geo = build_geometry(scene, scene_dir(scene))
    cam = camera_from_config(scene.camera, w, h)
    return T.triangle_list(geo, cam, None, samples)


def _per_sample(tris, ids):
    """The per-sample set-up kernel, called directly (the reference)."""
    h, w, s = ids.shape
    prim = np.empty((h, w, s), np.int32)
    z = np.empty((h, w, s), np.float32)
    b = np.empty((h, w, s, 2), np.float32)
    T._resolve_ids(ids, tris.face, tris.xy, tris.invw, tris.depth, tris.bary, tris.offsets,
                   prim, z, b)
    return prim, z, b


@pytest.mark.parametrize("samples", [1, 4])
def test_setup_rows_bitwise_equal_per_sample_setup(samples):
    w, h = 96, 64
    tris = _tris(samples, w, h)
    m = len(tris)
    assert m * T._NSETUP <= 2 * h * w * samples   # the set-up rows path is taken
    rng = np.random.default_rng(7)
    ids = rng.integers(-1, m, size=(h, w, samples)).astype(np.int32)
    ref = _per_sample(tris, ids)
    fb = T.fragments_from_ids(tris, ids.copy())
    for a, r in zip((fb.prim, fb.depth, fb.bary), ref):
        assert a.dtype == r.dtype and a.tobytes() == r.tobytes()
    assert np.array_equal(fb.prim >= 0, ids >= 0)
    # reuse_ids: the ids' storage becomes prim, the same bits
    own = ids.copy()
    fb2 = T.fragments_from_ids(tris, own, reuse_ids=True)
    assert fb2.prim is own
    for a, r in zip((fb2.prim, fb2.depth, fb2.bary), ref):
        assert a.tobytes() == r.tobytes()


def test_few_samples_per_triangle_takes_per_sample_setup():
    tris = _tris(1, 16, 12)
    ids = np.full((2, 2, 1), -1, np.int32)
    ids[0, 0, 0] = len(tris) - 1
    assert len(tris) * T._NSETUP > 2 * ids.size
    fb = T.fragments_from_ids(tris, ids)
    ref = _per_sample(tris, ids)
    for a, r in zip((fb.prim, fb.depth, fb.bary), ref):
        assert a.tobytes() == r.tobytes()
    assert fb.prim[0, 0, 0] == tris.face[-1] and (fb.prim.ravel()[1:] == -1).all()
