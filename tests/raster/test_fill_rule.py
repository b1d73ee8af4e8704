"""Top-left fill rule: a tessellated square covers every sample inside exactly once."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

from renderlab.raster.rasterize import coverage_counts
from renderlab.raster.samples import sample_offsets
from renderlab.raster.setup import prepare
from tests.helpers import grid, mesh, pixel_ortho, point_in_triangles_count, raster_to_world

W = H = 64


def _counts(points2d, tris, samples=1, flip=None):
    """Coverage counts (H, W, S) of raster-space triangles under the pixel-exact camera."""
    tris = np.asarray(tris)
    if flip is not None:
        tris = np.where(flip[:, None], tris[:, [0, 2, 1]], tris)
    g = mesh(raster_to_world(points2d, W, H, -1.0), tris)
    return coverage_counts(prepare(g, pixel_ortho(W, H), None, samples))


def _sample_points(samples=1):
    off = sample_offsets(samples)
    jj, ii = np.meshgrid(np.arange(W), np.arange(H))
    return np.stack([jj[..., None] + off[:, 0], ii[..., None] + off[:, 1]], axis=-1)


def _half_open_square(p, x0, y0, x1, y1):
    """The perturbation model's coverage of an axis-aligned square: [x0, x1) x [y0, y1)."""
    return (p[..., 0] >= x0) & (p[..., 0] < x1) & (p[..., 1] >= y0) & (p[..., 1] < y1)


@pytest.mark.parametrize("alternate", [False, True])
def test_grid_on_pixel_centres_exactly_once(alternate):
    # every vertex and many edges (horizontal, vertical, 45 degree) pass through centres
    pts, tris = grid(8.5, 8.5, 40.5, 40.5, 8, alternate)
    cnt = _counts(pts, tris)[..., 0]
    expect = _half_open_square(_sample_points()[:, :, 0], 8.5, 8.5, 40.5, 40.5)
    assert cnt.max() == 1                              # no double coverage anywhere
    assert np.array_equal(cnt == 1, expect)            # no gaps, exact outline
    assert cnt.sum() == 32 * 32


def test_fan_around_a_pixel_centre():
    # 12 triangles around the vertex (20.5, 20.5): its sample is covered exactly once
    ang = np.linspace(0, 2 * np.pi, 13)[:-1]
    ring = np.stack([20.5 + 9 * np.cos(ang), 20.5 + 9 * np.sin(ang)], axis=1)
    ring = np.round(ring * 2) / 2                       # ring vertices on the half grid too
    pts = np.vstack([[20.5, 20.5], ring])
    tris = np.array([[0, 1 + k, 1 + (k + 1) % 12] for k in range(12)])
    cnt = _counts(pts, tris)[..., 0]
    assert cnt[20, 20] == 1
    assert cnt.max() == 1
    ref = point_in_triangles_count(_sample_points()[:, :, 0].reshape(-1, 2), pts[tris])
    assert np.array_equal(cnt.ravel(), ref)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_delaunay_on_pixel_centres(seed):
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = 4.5, 6.5, 59.5, 57.5
    cells = rng.choice(50 * 48, size=150, replace=False)
    inner = np.stack([x0 + 1 + cells % 50, y0 + 1 + cells // 50], axis=1).astype(float)
    inner = inner[(inner[:, 0] < x1) & (inner[:, 1] < y1)]
    pts = np.vstack([[[x0, y0], [x1, y0], [x1, y1], [x0, y1]], inner])
    tris = Delaunay(pts).simplices
    flip = rng.random(len(tris)) < 0.5                   # both windings
    cnt = _counts(pts, tris, flip=flip)[..., 0]
    p = _sample_points()[:, :, 0]
    assert cnt.max() == 1
    assert np.array_equal(cnt == 1, _half_open_square(p, x0, y0, x1, y1))
    ref = point_in_triangles_count(p.reshape(-1, 2), pts[tris])
    assert np.array_equal(cnt.ravel(), ref)


@pytest.mark.parametrize("seed", [0, 1])
def test_delaunay_off_centres(seed):
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = 5.3, 7.8, 58.1, 55.35
    inner = np.stack([rng.uniform(x0, x1, 300), rng.uniform(y0, y1, 300)], axis=1)
    pts = np.vstack([[[x0, y0], [x1, y0], [x1, y1], [x0, y1]], inner])
    tris = Delaunay(pts).simplices
    cnt = _counts(pts, tris, flip=rng.random(len(tris)) < 0.5)[..., 0]
    p = _sample_points()[:, :, 0]
    inside = (p[..., 0] > x0) & (p[..., 0] < x1) & (p[..., 1] > y0) & (p[..., 1] < y1)
    assert cnt.max() == 1
    assert np.array_equal(cnt == 1, inside)
    assert cnt.sum() == 53 * 47


@pytest.mark.parametrize("samples", [4, 16])
def test_grid_exactly_once_with_subsamples(samples):
    # edges on the sub-sample lattice (quarter pixels) for 4 and 16 samples
    pts, tris = grid(8.25, 8.25, 40.25, 40.25, 16)
    cnt = _counts(pts, tris, samples)
    expect = _half_open_square(_sample_points(samples), 8.25, 8.25, 40.25, 40.25)
    assert cnt.max() == 1
    assert np.array_equal(cnt == 1, expect)


@pytest.mark.parametrize("size", [50, 90])
def test_shared_edges_bitwise_consistent_when_projection_rounds(size):
    # a non-power-of-two image: projecting pixel-centre vertices rounds, so many samples
    # sit within round-off of an edge; only bitwise-opposite edge values of the two
    # triangles sharing each edge keep the coverage exactly once
    cam = pixel_ortho(size, size)
    n = 20
    lo, hi = 5.5, size - 4.5
    pts, tris = grid(lo, lo, hi, hi, n)
    world = np.column_stack([pts[:, 0] - size / 2, size / 2 - pts[:, 1], np.full(len(pts), -1.0)])
    # cells of 2 (4) pixels: every diagonal passes within round-off of pixel centres
    g = mesh(world, tris)
    t = prepare(g, cam, None, 1)
    cnt = coverage_counts(t)[..., 0]
    assert cnt.max() == 1
    # every sample strictly inside the outline (away from its boundary) exactly once
    r = t.scr[:, :2]
    x0, x1 = r[:, 0].min(), r[:, 0].max()
    y0, y1 = r[:, 1].min(), r[:, 1].max()
    c = np.arange(size) + 0.5
    cx, cy = np.meshgrid(c, c)
    inner = (cx > x0 + 1e-6) & (cx < x1 - 1e-6) & (cy > y0 + 1e-6) & (cy < y1 - 1e-6)
    assert np.all(cnt[inner] == 1)


@pytest.mark.parametrize("n, x0, y0", [(32, 8.5, 8.5), (40, 8.3, 8.6), (64, 8.5, 8.5)])
def test_pixel_sized_triangles_exactly_once(n, x0, y0):
    # triangles of about one pixel or less (the rasterizer's 2 x 2 fast path)
    pts, tris = grid(x0, y0, x0 + 32, y0 + 32, n)
    cnt = _counts(pts, tris)[..., 0]
    expect = _half_open_square(_sample_points()[:, :, 0], x0, y0, x0 + 32, y0 + 32)
    assert cnt.max() == 1
    assert np.array_equal(cnt == 1, expect)
    ref = point_in_triangles_count(_sample_points()[:, :, 0].reshape(-1, 2), pts[tris])
    assert np.array_equal(cnt.ravel(), ref)
