"""Sub-pixel samples: coverage of an edge with samples = 4 (and 16)."""

import numpy as np
import pytest

from renderlab.raster.samples import sample_offsets
from renderlab.visibility import METHODS
from tests.helpers import mesh, pixel_ortho, point_in_triangles_count, raster_to_world, tol

W = H = 32


def _render(pts2d, tris, samples):
    g = mesh(raster_to_world(pts2d, W, H, -1.0), tris)
    return METHODS["zbuffer"](g, pixel_ortho(W, H), None, samples)


def test_vertical_edge_half_covers_a_column():
    # left edge at x = 10.4: column 10 has sub-samples at x = 10.25 (out) and 10.75 (in)
    fb = _render([[10.4, 4.0], [24.0, 4.0], [24.0, 28.0], [10.4, 28.0]], [[0, 1, 2], [0, 2, 3]], 4)
    cov = fb.coverage
    assert np.all(cov[4:28, 10] == 0.5)
    assert np.all(cov[4:28, 11:24] == 1.0)
    assert np.all(cov[4:28, 9] == 0.0) and np.all(cov[4:28, 24] == 0.0)
    assert fb.prim.shape == (H, W, 4)
    # the sub-samples of one pixel: (0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)
    assert (fb.prim[10, 10] >= 0).tolist() == [False, True, False, True]


@pytest.mark.parametrize("samples", [4, 16])
def test_diagonal_edge_matches_point_counts(samples):
    pts = np.array([[3.3, 2.1], [29.2, 7.7], [9.6, 30.4]])
    fb = _render(pts, [[0, 1, 2]], samples)
    off = sample_offsets(samples)
    jj, ii = np.meshgrid(np.arange(W), np.arange(H))
    sp = np.stack([jj[..., None] + off[:, 0], ii[..., None] + off[:, 1]], -1).reshape(-1, 2)
    ref = point_in_triangles_count(sp, pts[None]).reshape(H, W, samples)
    assert np.array_equal(fb.prim >= 0, ref == 1)
    cov = fb.coverage
    partial = (cov > 0) & (cov < 1)
    assert partial.sum() > 20                       # the edges really are anti-aliased
    (ax, ay), (bx, by) = pts[1] - pts[0], pts[2] - pts[0]
    area = 0.5 * abs(ax * by - ay * bx)
    assert abs(cov.sum() - area) < 0.02 * area      # box-filtered coverage ~ area


def test_depth_and_bary_per_sample():
    pts = np.array([[2.0, 2.0], [30.0, 2.0], [2.0, 30.0]])
    fb = _render(pts, [[0, 1, 2]], 4)
    off = sample_offsets(4)
    hit = fb.prim >= 0
    i, j, s = np.nonzero(hit)
    px, py = j + off[s, 0], i + off[s, 1]
    # orthographic, raster-aligned: b1 = (px - 2) / 28, b2 = (py - 2) / 28
    np.testing.assert_allclose(fb.bary[hit][:, 0], (px - 2) / 28, atol=tol.f32)
    np.testing.assert_allclose(fb.bary[hit][:, 1], (py - 2) / 28, atol=tol.f32)
    assert np.all(fb.depth[hit] == 11.0)
