"""A 200 x 200 tessellated plane (80,000 triangles) under every visibility method, checked
for cracks: the plane is larger than the view, so every sample must be covered (a crack
along a shared edge is an uncovered sample), and every depth method must pick the same
triangle as the depth buffer at every sample (one plane: no overlaps, so the winner is
the one triangle whose closed-open area holds the sample). With in-plane jitter of the
interior vertices the triangles become irregular and thin; the checks are the same. The
jitter stays below a quarter cell per axis: a corner then moves less than half the
smallest altitude (cell / sqrt 2), so no triangle folds over its neighbour (a fold would be
coplanar overlap, the z-fighting case of test_05).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.helpers import grid, look_at, mesh
from tests.stress.common import (STRESS, VIS, assert_fragments_finite, examples, measure,
                                 visibility_every_method)

N = 200
SIZE = 256 if STRESS else 48


def plane(jitter=0.0, seed=0, alternate=True):
    """(Geometry) of the N x N grid over [-4, 4]^2 in the plane y = 0."""
    pts, faces = grid(-4.0, -4.0, 4.0, 4.0, N, alternate)
    if jitter:
        rng = np.random.default_rng(seed)
        interior = (np.abs(pts) < 4.0 - 1e-9).all(axis=1)
        pts = pts + interior[:, None] * rng.uniform(-jitter, jitter, pts.shape) * (8.0 / N)
    v = np.column_stack([pts[:, 0], np.zeros(len(pts)), pts[:, 1]])
    return mesh(v, faces, smooth=False)


CAMERAS = {
    "oblique": dict(origin=(0.3, 1.5, 1.0), target=(0.0, 0.0, -0.5), fov=40),
    "above": dict(origin=(0.01, 3.0, 0.02), target=(0.0, 0.0, 0.0), fov=60,
                  up=(0.0, 0.0, -1.0)),
}


def check(geometry, camera):
    bufs = visibility_every_method(geometry, camera)
    ref = bufs["zbuffer"].prim
    out = {}
    for m, fb in bufs.items():
        assert_fragments_finite(fb)
        holes = int(np.count_nonzero(fb.prim < 0))
        differ = int(np.count_nonzero(fb.prim != ref))
        out[m] = (holes, differ)
    assert out == {m: (0, 0) for m in bufs}, out
    return out


@pytest.mark.parametrize("view", CAMERAS)
def test_grid_plane_has_no_cracks(view):
    cam = look_at(width=SIZE, height=SIZE, near=0.05, **CAMERAS[view])
    check(plane(), cam)
    measure(f"200x200 plane, {view}", f"{SIZE}x{SIZE}: 0 holes, ids identical under "
                                      f"{len(VIS)} methods")


@examples(2, full=12)
@given(jitter=st.floats(0.0, 0.24), seed=st.integers(0, 2 ** 16))
def test_jittered_plane_has_no_cracks(jitter, seed):
    cam = look_at(width=SIZE, height=SIZE, near=0.05, **CAMERAS["oblique"])
    check(plane(jitter, seed, alternate=False), cam)
