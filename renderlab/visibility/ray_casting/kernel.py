"""The fast path of ray casting: the same walk as :mod:`.reference`, compiled and parallel
over image rows.

For each sample the ray leaves the eye (an orthographic camera: the eye's plane) through
the sample point. The walk visits the nearer child first and skips a box the ray enters
beyond the nearest hit so far (plus a small margin: a box is only a bound), so a sample
typically tests a handful of triangles. Whether the ray hits a triangle, and how near, is
the raster core's decision at the sample (:mod:`renderlab.raster.core`), which is why the
result is the depth buffer's, edge for edge.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.core import covers, depth_at, nearer
from renderlab.visibility.ray_casting.bvh import slab

__all__ = ["cast"]

#: A box is skipped when the ray enters it beyond the nearest hit's depth times this.
_PRUNE = 1.0 + 1e-6


@njit(cache=True)
def _view_depth(zn, perspective, p22, p23):
    """View depth (along forward) of NDC depth ``zn``: the projection inverted."""
    if perspective:
        den = zn + p22
        return p23 / den if den != 0.0 else np.inf
    return (p23 - zn) / p22


@njit(cache=True, parallel=True)
def cast(E, TL, inva, z, face_start, lo, hi, left, right, start, count, order, offsets,
         width, height, eye, forward, right_v, up, half_w, half_h, perspective, p22, p23,
         stack_size, ids, visits, tests):
    """Cast one ray per sample and keep the nearest triangle it hits.

    Parameters
    ----------
    E, TL, inva : the raster core's triangle table (:func:`renderlab.raster.core.triangle_table`)
    z : (m, 3) float64
        NDC z of the listed triangles' corners.
    face_start : (nf + 1,) int64
        Face f's listed triangles are ``face_start[f]:face_start[f + 1]``.
    lo, hi, left, right, start, count, order :
        The BVH (:class:`renderlab.visibility.ray_casting.bvh.Bvh`).
    offsets : (S, 2) float64
    width, height : int
    eye, forward, right_v, up : (3,) float64
        The camera's frame.
    half_w, half_h : float
        Its half extents (tangents for a perspective camera).
    perspective : bool
    p22, p23 : float
        The projection's z row (to turn an NDC depth back into a view depth).
    stack_size : int
        The BVH's depth plus two: a depth-first walk holds at most one waiting sibling per
        level and the two children of the node it opened.
    ids : (H, W, S) int32
        Out: the listed triangle each sample sees, -1 for none.
    visits, tests : (H, W) int32
        Out: BVH nodes entered and triangles tested per pixel (summed over its samples).
    """
    S = offsets.shape[0]
    for i in prange(height):
        stack = np.empty(stack_size, np.int32)
        for j in range(width):
            nv = 0
            nt = 0
            for s in range(S):
                px = j + offsets[s, 0]
                py = i + offsets[s, 1]
                xn = 2.0 * px / width - 1.0
                yn = 1.0 - 2.0 * py / height
                sx = xn * half_w
                sy = yn * half_h
                if perspective:
                    ox, oy, oz = eye[0], eye[1], eye[2]
                    dx = forward[0] + sx * right_v[0] + sy * up[0]
                    dy = forward[1] + sx * right_v[1] + sy * up[1]
                    dz = forward[2] + sx * right_v[2] + sy * up[2]
                else:
                    ox = eye[0] + sx * right_v[0] + sy * up[0]
                    oy = eye[1] + sx * right_v[1] + sy * up[1]
                    oz = eye[2] + sx * right_v[2] + sy * up[2]
                    dx, dy, dz = forward[0], forward[1], forward[2]
                ix = 1.0 / dx if dx != 0.0 else np.inf
                iy = 1.0 / dy if dy != 0.0 else np.inf
                iz = 1.0 / dz if dz != 0.0 else np.inf
                best_z = np.inf
                best_t = -1
                limit = np.inf
                stack[0] = 0
                top = 1
                while top > 0:
                    top -= 1
                    node = stack[top]
                    tn = slab(lo, hi, node, ox, oy, oz, ix, iy, iz)
                    if tn == np.inf or tn > limit:
                        continue
                    nv += 1
                    if left[node] < 0:
                        for k in range(start[node], start[node] + count[node]):
                            f = order[k]
                            for t in range(face_start[f], face_start[f + 1]):
                                nt += 1
                                inside, e0, e1, e2 = covers(E, TL, t, px, py)
                                if inside:
                                    zz = depth_at(z, inva, t, e0, e1, e2)
                                    if nearer(zz, t, best_z, best_t):
                                        best_z = zz
                                        best_t = t
                                        limit = _view_depth(zz, perspective, p22,
                                                            p23) * _PRUNE + 1e-12
                        continue
                    a, b = left[node], right[node]
                    ta = slab(lo, hi, a, ox, oy, oz, ix, iy, iz)
                    tb = slab(lo, hi, b, ox, oy, oz, ix, iy, iz)
                    if ta > tb:
                        a, b = b, a
                        ta, tb = tb, ta
                    # the farther child goes under the nearer, which is walked first
                    if tb < np.inf and tb <= limit:
                        stack[top] = b
                        top += 1
                    if ta < np.inf and ta <= limit:
                        stack[top] = a
                        top += 1
                ids[i, j, s] = best_t
            visits[i, j] = nv
            tests[i, j] = nt


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
