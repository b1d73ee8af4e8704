"""Ray casting as it is stated (Appel 1968), in plain Python: one ray per sample, the
nearest surface it hits is the visible one.

This is the readable version, beside the compiled :mod:`.kernel`; both give the same ids,
sample for sample (the method's tests compare them). It is slow (a Python loop over every
sample), so use it on small images::

    renderlab render scene.yaml render.visibility=ray_casting \\
        render.ray_casting.implementation=reference image.width=64 image.height=48

The steps, for every sample of every pixel:

1. **Make the ray.** From the eye through the sample's point on the image plane (for an
   orthographic camera: from the sample's point on the eye's plane, along the view
   direction). Its parameter ``t`` is the view depth: distance along the view direction.
2. **Walk the bounding volume hierarchy** (:mod:`.bvh`), nearest box first. A box the ray
   misses cannot hold a hit; a box it enters beyond the nearest hit found so far cannot
   hold a nearer one. Both are skipped with all they contain.
3. **Test the triangles of each leaf reached.** The ray hits a triangle when the sample lies
   inside the triangle's projection (its three edge functions, with the top-left rule for
   samples exactly on an edge) and its depth there is the plane's depth at the sample:
   :mod:`renderlab.raster.core`, the depth buffer's own test, so edges and ties are
   decided as the depth buffer decides them.
4. **Keep the nearest hit**; on equal depth, the triangle listed first.

The functions called here are the raster core's and the BVH's own, run as plain Python
(``.py_func``): one definition of each test, two ways of running it.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.core import covers, depth_at, nearer
from renderlab.visibility.ray_casting.bvh import slab

__all__ = ["cast", "camera_ray"]

_covers, _depth_at, _nearer, _slab = (covers.py_func, depth_at.py_func, nearer.py_func,
                                      slab.py_func)


def camera_ray(camera, px: float, py: float):
    """Step 1: the ray through raster point ``(px, py)``.

    Returns
    -------
    origin, direction : (3,) float64
        ``direction . camera.forward == 1``, so the ray's ``t`` is the view depth.
    """
    sx = (2.0 * px / camera.width - 1.0) * camera.half_width
    sy = (1.0 - 2.0 * py / camera.height) * camera.half_height
    across = sx * camera.right + sy * camera.up
    if camera.perspective:
        return camera.eye.astype(np.float64), camera.forward + across
    return camera.eye + across, camera.forward.astype(np.float64)


def _inverse(d):
    return tuple(1.0 / c if c != 0.0 else np.inf for c in d)


def nearest_hit(table, face_start, bvh, origin, direction, px, py, view_depth):
    """Steps 2 to 4 for one ray: (the listed triangle it sees or -1, boxes entered,
    triangles tested)."""
    E, TL, inva, z = table
    o, inv = tuple(origin), _inverse(direction)
    best_z, best_t, limit = np.inf, -1, np.inf
    entered = tested = 0
    waiting = [0]                               # the root
    while waiting:
        node = waiting.pop()
        enters = _slab(bvh.lo, bvh.hi, node, *o, *inv)
        if enters == np.inf or enters > limit:
            continue                            # missed, or beyond the nearest hit
        entered += 1
        if bvh.left[node] < 0:                  # a leaf: test its triangles
            for f in bvh.order[bvh.start[node]:bvh.start[node] + bvh.count[node]]:
                for t in range(face_start[f], face_start[f + 1]):
                    tested += 1
                    inside, e0, e1, e2 = _covers(E, TL, t, px, py)
                    if not inside:
                        continue
                    d = _depth_at(z, inva, t, e0, e1, e2)
                    if _nearer(d, t, best_z, best_t):
                        best_z, best_t = d, t
                        limit = view_depth(d) * (1.0 + 1e-6) + 1e-12
            continue
        near, far = bvh.left[node], bvh.right[node]
        t_near = _slab(bvh.lo, bvh.hi, near, *o, *inv)
        t_far = _slab(bvh.lo, bvh.hi, far, *o, *inv)
        if t_near > t_far:
            near, far, t_near, t_far = far, near, t_far, t_near
        waiting += [c for c, tc in ((far, t_far), (near, t_near))
                    if tc < np.inf and tc <= limit]
    return best_t, entered, tested


def cast(table, face_start, bvh, camera, offsets, view_depth):
    """Every sample's visible triangle.

    Parameters
    ----------
    table : tuple
        ``(E, TL, inva, z)``: the raster core's triangle table and the corners' NDC z.
    face_start : (nf + 1,) int64
        Face f's listed triangles are ``face_start[f]:face_start[f + 1]``.
    bvh : renderlab.visibility.ray_casting.bvh.Bvh
    camera : renderlab.scene.camera.CameraModel
    offsets : (S, 2) float64
        Sample offsets within a pixel.
    view_depth : callable(float) -> float
        NDC depth to view depth (the ray's ``t``).

    Returns
    -------
    ids : (H, W, S) int32
        Listed triangle per sample, -1 where the ray hits nothing.
    visits, tests : (H, W) int32
        Boxes entered and triangles tested per pixel, summed over its samples.
    """
    h, w, n = camera.height, camera.width, len(offsets)
    ids = np.full((h, w, n), -1, np.int32)
    visits = np.zeros((h, w), np.int32)
    tests = np.zeros((h, w), np.int32)
    for i in range(h):
        for j in range(w):
            for s, (dx, dy) in enumerate(offsets):
                px, py = j + dx, i + dy
                origin, direction = camera_ray(camera, px, py)
                ids[i, j, s], v, t = nearest_hit(table, face_start, bvh, origin, direction,
                                                 px, py, view_depth)
                visits[i, j] += v
                tests[i, j] += t
    return ids, visits, tests
