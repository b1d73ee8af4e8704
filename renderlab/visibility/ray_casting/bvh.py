"""A bounding volume hierarchy over a scene's world-space triangles, built once per scene.

Ray casting asks, for every ray, which triangles it may hit; testing them all costs
(rays x triangles). A BVH answers with a walk down a binary tree of axis-aligned boxes:
a box the ray misses, or enters beyond the nearest hit found so far, is skipped with
everything inside it. Built by median split: a node's triangles are sorted by their box
centres along the widest axis of those centres and halved, down to leaves of at most
:data:`LEAF_SIZE` triangles. Every box is grown by a relative :data:`PAD` so that rounding
never lets a ray miss the box of a triangle it touches (the decision whether it hits is
made elsewhere, exactly).

The tree depends only on the triangles, so it is built once per scene and found again by
their content (:func:`scene_bvh`); a new camera, new methods or new lights reuse it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["Bvh", "LEAF_SIZE", "PAD", "build_bvh", "scene_bvh", "slab"]

#: Most triangles in one leaf.
LEAF_SIZE = 4
#: Boxes are grown by this fraction of the scene's size (see the module's note).
PAD = 1e-7


@dataclass(frozen=True)
class Bvh:
    """A flattened BVH.

    Attributes
    ----------
    lo, hi : (n, 3) float64
        Each node's box (grown by :data:`PAD`).
    left, right : (n,) int32
        Children of an inner node; -1 for a leaf.
    start, count : (n,) int32
        A leaf's triangles: ``order[start:start + count]``.
    order : (nf,) int32
        Face indices, leaf by leaf.
    depth : int
        Levels from the root to the deepest leaf.
    seconds : float
        Time the build took.
    """

    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    right: np.ndarray
    start: np.ndarray
    count: np.ndarray
    order: np.ndarray
    depth: int
    seconds: float

    @property
    def n_nodes(self) -> int:
        return len(self.left)


@njit(cache=True)
def _build(tlo, thi, leaf_size, lo, hi, left, right, start, count, order):
    """Median-split build into preallocated node arrays; returns (nodes used, depth)."""
    nf = tlo.shape[0]
    for k in range(nf):
        order[k] = k
    cen = 0.5 * (tlo + thi)
    # the work list holds (node, first, last + 1, level)
    stack = np.empty((2 * max(nf, 1) + 8, 4), np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = 0, 0, nf, 1
    top = 1
    used = 1
    deepest = 1
    while top > 0:
        top -= 1
        node, a, b, level = stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3]
        deepest = max(deepest, level)
        for c in range(3):
            lo[node, c] = np.inf
            hi[node, c] = -np.inf
        cmin = np.full(3, np.inf)
        cmax = np.full(3, -np.inf)
        for k in range(a, b):
            f = order[k]
            for c in range(3):
                lo[node, c] = min(lo[node, c], tlo[f, c])
                hi[node, c] = max(hi[node, c], thi[f, c])
                cmin[c] = min(cmin[c], cen[f, c])
                cmax[c] = max(cmax[c], cen[f, c])
        axis = 0
        for c in range(1, 3):
            if cmax[c] - cmin[c] > cmax[axis] - cmin[axis]:
                axis = c
        if b - a <= leaf_size or cmax[axis] <= cmin[axis]:
            left[node] = -1
            right[node] = -1
            start[node] = a
            count[node] = b - a
            continue
        keys = np.empty(b - a)
        for k in range(a, b):
            keys[k - a] = cen[order[k], axis]
        sub = order[a:b][np.argsort(keys, kind="mergesort")]
        order[a:b] = sub
        mid = (a + b) // 2
        left[node], right[node] = used, used + 1
        start[node] = a
        count[node] = 0
        stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = used + 1, mid, b, level + 1
        stack[top + 1, 0], stack[top + 1, 1] = used, a
        stack[top + 1, 2], stack[top + 1, 3] = mid, level + 1
        top += 2
        used += 2
    return used, deepest


def build_bvh(vertices, faces, leaf_size: int = LEAF_SIZE) -> Bvh:
    """Build the BVH of a triangle mesh.

    Parameters
    ----------
    vertices : (nv, 3) float
        World-space positions.
    faces : (nf, 3) int
    leaf_size : int

    Returns
    -------
    Bvh
    """
    t0 = time.perf_counter()
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    corners = v[f] if len(f) else np.zeros((0, 3, 3))
    tlo, thi = corners.min(axis=1), corners.max(axis=1)
    scale = float(np.abs(v).max() + np.ptp(v, axis=0).max()) if len(v) else 1.0
    pad = PAD * max(scale, 1e-300)
    tlo, thi = tlo - pad, thi + pad
    nmax = max(1, 2 * len(f))
    lo, hi = np.empty((nmax, 3)), np.empty((nmax, 3))
    left, right = np.empty(nmax, np.int32), np.empty(nmax, np.int32)
    start, count = np.empty(nmax, np.int32), np.empty(nmax, np.int32)
    order = np.empty(len(f), np.int32)
    if len(f):
        used, depth = _build(tlo, thi, leaf_size, lo, hi, left, right, start, count, order)
    else:
        used, depth = 1, 1
        lo[0], hi[0], left[0], right[0], start[0], count[0] = np.inf, -np.inf, -1, -1, 0, 0
    return Bvh(lo=lo[:used].copy(), hi=hi[:used].copy(), left=left[:used].copy(),
               right=right[:used].copy(), start=start[:used].copy(),
               count=count[:used].copy(), order=order, depth=int(depth),
               seconds=time.perf_counter() - t0)


def scene_bvh(geometry) -> Bvh:
    """The BVH of ``geometry``'s faces, built the first time these triangles are seen
    (:func:`renderlab.scene.derived.derived`)."""
    from renderlab.scene.derived import derived

    return derived(geometry, "bvh", lambda g: build_bvh(g.vertices, g.faces))


@njit(cache=True)
def slab(lo, hi, node, ox, oy, oz, ix, iy, iz):
    """Where the ray ``o + t d`` (``ix, iy, iz`` = 1 / d, inf for a zero component)
    enters node's box: the entry ``t`` (at least 0), or inf when it misses."""
    tmin = 0.0
    tmax = np.inf
    for c in range(3):
        o = ox if c == 0 else (oy if c == 1 else oz)
        inv = ix if c == 0 else (iy if c == 1 else iz)
        a, b = lo[node, c], hi[node, c]
        if np.isinf(inv):
            if o < a or o > b:
                return np.inf
            continue
        t1 = (a - o) * inv
        t2 = (b - o) * inv
        if t1 > t2:
            t1, t2 = t2, t1
        tmin = max(tmin, t1)
        tmax = min(tmax, t2)
        if tmin > tmax:
            return np.inf
    return tmin


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
