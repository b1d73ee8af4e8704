"""The registry, the FragmentBuffer contract and the stage's counters."""

import numpy as np

from renderlab.raster.fragments import FragmentBuffer
from renderlab.visibility import METHODS
from tests.helpers import look_at, mesh, pixel_ortho, raster_to_world


def test_registry_signature_and_types():
    assert {"zbuffer", "backface_only"} <= set(METHODS)
    v = raster_to_world([[2.5, 2.5], [12.5, 2.5], [2.5, 12.5]], 16, 16, -1.0)
    g = mesh(v, [[0, 1, 2]])
    for name in ("zbuffer", "backface_only"):
        fb = METHODS[name](g, pixel_ortho(16, 16), None, 4)
        assert isinstance(fb, FragmentBuffer)
        assert fb.prim.shape == (16, 16, 4) and fb.prim.dtype == np.int32
        assert fb.depth.shape == (16, 16, 4) and fb.depth.dtype == np.float32
        assert fb.bary.shape == (16, 16, 4, 2) and fb.bary.dtype == np.float32
        assert fb.offsets.shape == (4, 2)
        assert np.all(np.isinf(fb.depth[fb.prim < 0]))


def test_counters():
    # 0: drawn; 1: culled; 2: crosses the near plane; 3: behind the eye; 4: degenerate
    v = np.array([[0.5, -1, -5.0], [2.5, -1, -5.0], [1.5, 1, -5.0],
                  [-1, -1, -6.0], [1, -1, -6.0], [0, 1, -6.0],
                  [-1, -1, -0.1], [-0.5, -1, -5.0], [-1.5, 1, -5.0],
                  [-1, -1, 2.0], [1, -1, 2.0], [0, 1, 2.0],
                  [-1, -1, -4.0], [0, 0, -4.0], [1, 1, -4.0]])
    g = mesh(v, np.arange(15).reshape(5, 3))
    cam = look_at((0, 0, 0), (0, 0, -1), fov=60, width=40, height=40, near=0.5)
    mask = np.array([True, False, True, True, True])
    fb = METHODS["zbuffer"](g, cam, mask, 1)
    st = fb.stats
    assert st["triangles_in"] == 5
    assert st["culled"] == 1
    assert st["rejected"] == 1
    assert st["clipped"] == 1
    assert st["empty"] == 1
    assert st["rasterized"] >= 2
    visible = int((fb.prim >= 0).sum())
    assert st["samples_visible"] == visible
    assert st["samples_covered"] >= st["samples_written"] >= visible
    assert set(np.unique(fb.prim)) == {-1, 0, 2}
