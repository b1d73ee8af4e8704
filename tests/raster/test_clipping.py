"""Homogeneous clipping: triangles crossing the near (or far) plane, or reaching behind the
eye, render exactly their visible part, compared with brute-force ray casting."""

import numpy as np
import pytest

from renderlab.raster.rasterize import coverage_counts
from renderlab.raster.setup import prepare
from renderlab.visibility import METHODS
from tests.helpers import grid, look_at, mesh, raycast, tol


def _camera(**kw):
    kw.setdefault("width", 80)
    kw.setdefault("height", 64)
    return look_at((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), fov=70, near=1.0, far=50.0, **kw)


def _check_against_raycast(g, cam, min_hits=50):
    fb = METHODS["zbuffer"](g, cam, None, 1)
    prim, depth, bary, margin = raycast(g, cam)
    got, want = fb.prim[..., 0], prim[..., 0]
    differ = got != want
    # a differing sample must be a tie: on an edge of the triangle, or on the near plane
    near_edge = np.abs(margin[..., 0]) < tol.edge
    assert np.all(near_edge[differ]), np.argwhere(differ & ~near_edge)[:10]
    assert differ.sum() <= 2
    both = (got >= 0) & ~differ
    assert both.sum() >= min_hits
    np.testing.assert_allclose(fb.depth[..., 0][both], depth[..., 0][both], rtol=tol.f32)
    np.testing.assert_allclose(fb.bary[..., 0, :][both], bary[..., 0, :][both], atol=tol.f32)
    return fb


def test_triangle_crossing_near_plane():
    # one vertex between the eye and the near plane (depth 0.5 < near = 1)
    g = mesh([[-0.2, -0.1, -0.5], [3.0, -1.0, -6.0], [-2.0, 2.5, -8.0]], [[0, 1, 2]])
    fb = _check_against_raycast(g, _camera())
    assert fb.stats["clipped"] == 1 and fb.stats["rasterized"] >= 1


@pytest.mark.parametrize("behind", [1, 2])
def test_vertices_behind_the_eye(behind):
    # behind = number of vertices with negative depth; the naive projection would flip
    # them through the eye and "explode" the triangle
    v = np.array([[-1.5, -1.0, -4.0], [2.0, -0.5, 3.0], [0.5, 1.5, -5.0]])
    if behind == 2:
        v = np.array([[-1.5, -1.0, -4.0], [2.0, -0.5, 3.0], [-0.5, 1.5, 2.0]])
    g = mesh(v, [[0, 1, 2]])
    cam = _camera()
    fb = _check_against_raycast(g, cam)
    assert fb.stats["clipped"] == 1


def test_triangle_crossing_far_plane():
    g = mesh([[-8.0, -6.0, -12.0], [10.0, -8.0, -90.0], [-6.0, 9.0, -40.0]], [[0, 1, 2]])
    cam = _camera()
    fb = _check_against_raycast(g, cam, min_hits=300)
    assert fb.stats["clipped"] == 1
    assert np.nanmax(np.where(fb.prim >= 0, fb.depth, np.nan)) <= cam.far * (1 + tol.f32)


def test_huge_triangle_guard_band():
    # far beyond the viewport on every side: clipped against the guard band, covers all
    g = mesh([[-1e5, -1e5, -5.0], [1e5, -1e5, -5.0], [0.0, 1e5, -3.0]], [[0, 1, 2]])
    cam = _camera()
    fb = _check_against_raycast(g, cam)
    assert np.all(fb.prim == 0)


def test_entirely_outside_is_rejected_not_drawn():
    g = mesh([[-1, -1, 2.0], [1, -1, 3.0], [0, 1, 2.5],          # behind the eye
                       [-1, -1, -90.0], [1, -1, -95.0], [0, 1, -99.0],    # beyond far
                       [30, -1, -5.0], [40, -1, -5.0], [35, 1, -5.0]],    # off to the right
                      [[0, 1, 2], [3, 4, 5], [6, 7, 8]])
    fb = METHODS["zbuffer"](g, _camera(), None, 1)
    assert np.all(fb.prim == -1)
    assert fb.stats["rejected"] == 3 and fb.stats["rasterized"] == 0


def _floor(n=24, size=2.0, y=-0.2, z0=3.0, z1=-12.0):
    xz, tris = grid(-size, z0, size, z1, n)
    return mesh(np.column_stack([xz[:, 0], y + 0.05 * xz[:, 0], xz[:, 1]]), tris)


def test_clipped_mesh_is_watertight():
    # a floor from behind the eye to far away: many triangles cross the near plane, and
    # the edges they share are clipped independently by each; still exactly-once coverage
    g = _floor()
    cam = look_at((0.0, 0.3, 0.0), (0.0, -0.8, -1.0), fov=80, width=96, height=72, near=1.0)
    tris = prepare(g, cam, None, 1)
    assert tris.stats["clipped"] >= 30
    cnt = coverage_counts(tris)[..., 0]
    prim, _, _, margin = raycast(g, cam)
    hit = prim[..., 0] >= 0
    assert hit.sum() > 1500
    assert cnt.max() == 1                        # nothing covered twice
    assert np.all(cnt[hit] == 1)                 # no gaps where the floor is visible
    assert np.all(cnt[~hit] == 0)
    _check_against_raycast(g, cam, min_hits=1500)


@pytest.mark.parametrize("seed", range(4))
def test_random_triangles_near_the_eye(seed):
    rng = np.random.default_rng(seed)
    v = rng.uniform([-4, -4, -12], [4, 4, 3], size=(24, 3))
    f = np.arange(24).reshape(8, 3)
    g = mesh(v, f)
    cam = _camera(width=48, height=40)
    fb = METHODS["zbuffer"](g, cam, None, 1)
    prim, depth, bary, margin = raycast(g, cam)
    got, want = fb.prim[..., 0], prim[..., 0]
    differ = got != want
    # ties between triangles at equal depth are also allowed to differ
    d_other = np.where(got >= 0, fb.depth[..., 0], np.inf)
    tie = np.isclose(d_other, depth[..., 0], rtol=tol.f32)
    assert np.all((np.abs(margin[..., 0]) < tol.edge)[differ] | tie[differ])
    ok = (got >= 0) & ~differ
    np.testing.assert_allclose(fb.depth[..., 0][ok], depth[..., 0][ok], rtol=tol.f32)
    np.testing.assert_allclose(fb.bary[..., 0, :][ok], bary[..., 0, :][ok], atol=tol.f32)
