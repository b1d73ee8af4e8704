"""The A-buffer as the chapter states it (section 5.1, method 3), in plain Python.

    "Being a descendant of the Z-buffer algorithm, each position in the buffer can
    reference a linked list of surfaces. The key data structure in the A buffer is the
    accumulation buffer."

This is the readable version, beside the compiled :mod:`.kernel`; both give the same lists
and the same visible surface per sample (the method's tests compare them). It is slow (a
Python loop over every sample of every triangle's pixels), so use it on small images::

    renderlab render scene.yaml render.visibility=abuffer \\
        render.abuffer.implementation=reference image.width=64 image.height=48

The steps:

1. **The accumulation buffer.** Each position (pixel) has a *depth field* and a *surface
   data field*: with one surface, the depth field (``>= 0``) is that surface's depth; with
   several (``< 0``), the data field points to a linked list of them. Here every position
   holds a Python list of :class:`Surface` entries, one or more: the list's length is the
   depth field's sign.
2. **"It proceeds just like the depth buffer algorithm"**: every surface (screen triangle,
   in submission order) is scan-converted; at every pixel it overlaps, its *surface data*
   is appended to the pixel's list: *depth* (NDC z at the pixel centre), *surface
   identifier*, *opacity parameter* and *percent of area coverage*: "each pixel is made
   up of a group of sub-pixels", and the coverage is the mask of the sub-pixel samples the
   surface covers (the depth buffer's own inside test, :func:`renderlab.raster.core.covers`:
   every edge value > 0, or == 0 on a top-left edge).
3. **"The depth and opacity are used to determine the final color"**: a surface hidden at
   every sub-pixel it covers by a nearer opaque one cannot contribute; it is removed.
4. **Depth order**: each list front to back (nearest first; equal depths in submission
   order), as the shading stage composes it (:func:`renderlab.shading.composite.composite`
   gives the *RGB intensity* of each sub-pixel and "sums up all of its sub-pixels").
5. **The visible surface of each sub-pixel**: the nearest surface covering it (the depth
   buffer's answer, which the method must agree with when everything is opaque).

The raster core's helpers are run as plain Python (``.py_func``): one definition of the
inside test and of depth at a sample, two ways of running it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from renderlab.raster.core import covers, depth_at
from renderlab.raster.setup import sample_bbox
from renderlab.tolerances import TOL

__all__ = ["Surface", "accumulate", "remove_hidden", "depth_order", "visible_surface",
           "abuffer_lists"]

_covers, _depth_at, _box = covers.py_func, depth_at.py_func, sample_bbox.py_func


@dataclass
class Surface:
    """One entry of a pixel's list: the chapter's surface data for one triangle."""

    identifier: int            #: the surface identifier (listed triangle)
    depth: float               #: NDC z at the pixel centre (smaller is nearer)
    opaque: bool               #: opacity parameter >= 1
    coverage: int              #: bit s set where it covers sub-pixel sample s
    sample_depth: dict = field(default_factory=dict)   #: {s: NDC z} of the covered ones

    def covers(self, s: int) -> bool:
        return bool(self.coverage >> s & 1)


def accumulate(xy, tab, valid, opaque, offsets, width, height, exact=False) -> list:
    """Steps 1 and 2: the accumulation buffer, ``buffer[i][j]`` the list of pixel (i, j).

    ``xy`` (m, 3, 2) the raster corners; ``tab`` the raster core's ``(E, TL, inva, z)``
    (:func:`renderlab.raster.core.table_of`); ``valid``, ``opaque`` (m,) bool;
    ``offsets`` (S, 2) the sub-pixel samples. A triangle's pixels are those its bounding
    box reaches (:func:`renderlab.raster.setup.sample_bbox`, the depth buffer's).

    ``exact`` (``render.coverage: exact``): every pixel the triangle's box touches, and a
    surface that covers part of a pixel but none of its samples is listed too (coverage 0).
    """
    from renderlab.raster.pixel_area_reference import pixel_coverage

    E, TL, inva, zc = tab
    ox, oy = offsets[:, 0], offsets[:, 1]
    buffer = [[[] for _ in range(width)] for _ in range(height)]
    for t in range(len(valid)):
        if not valid[t]:
            continue                                # zero area: covers nothing
        (xmin, ymin), (xmax, ymax) = xy[t].min(0), xy[t].max(0)
        i0, i1, j0, j1 = _box(xmin, xmax, ymin, ymax, ox.min(), ox.max(), oy.min(),
                              oy.max(), width, height)
        if exact:
            i0, i1 = max(0, int(np.floor(ymin))), min(height - 1, int(np.ceil(ymax)) - 1)
            j0, j1 = max(0, int(np.floor(xmin))), min(width - 1, int(np.ceil(xmax)) - 1)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                surface = Surface(t, np.nan, bool(opaque[t]), 0)
                for s, (dx, dy) in enumerate(offsets):
                    inside, e0, e1, e2 = _covers(E, TL, t, j + dx, i + dy)
                    if inside:
                        surface.coverage |= 1 << s
                        surface.sample_depth[s] = _depth_at(zc, inva, t, e0, e1, e2)
                if surface.coverage or (exact and pixel_coverage(xy[t], i, j)
                                        > TOL.coverage_overlap):
                    _, e0, e1, e2 = _covers(E, TL, t, j + 0.5, i + 0.5)
                    surface.depth = _depth_at(zc, inva, t, e0, e1, e2)
                    buffer[i][j].append(surface)    # the pointer to the next surface
    return buffer


def _nearest_opaque(surfaces, s):
    """(depth, identifier) of the nearest opaque surface at sample s, None if none (a NaN
    depth is never the nearest)."""
    found = [(f.sample_depth[s], f.identifier) for f in surfaces
             if f.opaque and f.covers(s) and f.sample_depth[s] == f.sample_depth[s]]
    return min(found, default=None)


def remove_hidden(surfaces, n_samples) -> list:
    """Step 3: the surfaces seen at some sub-pixel they cover: nothing opaque there, or
    in front of (or being) the nearest opaque surface; a NaN depth is never hidden."""
    nearest = [_nearest_opaque(surfaces, s) for s in range(n_samples)]

    def seen(f, s):
        z = f.sample_depth[s]
        return nearest[s] is None or z != z or (z, f.identifier) <= nearest[s]

    # a surface between the samples (exact coverage) is not hidden by them
    return [f for f in surfaces
            if f.coverage == 0 or any(seen(f, s) for s in f.sample_depth)]


def depth_order(surfaces) -> list:
    """Step 4: front to back, each surface inserted after every one not behind it (by
    depth, then identifier: equal depths stay in submission order)."""
    ordered = []
    for f in surfaces:
        k = len(ordered)
        while k > 0 and (ordered[k - 1].depth > f.depth or (
                ordered[k - 1].depth == f.depth and ordered[k - 1].identifier > f.identifier)):
            k -= 1
        ordered.insert(k, f)
    return ordered


def visible_surface(surfaces, s) -> int:
    """Step 5: the nearest surface covering sample s (least depth, then identifier; a
    NaN or +inf depth never shows), -1 if none."""
    found = [(f.sample_depth[s], f.identifier) for f in surfaces
             if f.covers(s) and f.sample_depth[s] < np.inf]
    return min(found)[1] if found else -1


def abuffer_lists(xy, tab, valid, opaque, offsets, width, height, exact=False):
    """The whole method: the lists, flattened as
    :class:`~renderlab.raster.fragment_lists.FragmentLists` holds them, and the visible
    surface of every sample.

    Returns
    -------
    pixel_start : (H*W + 1,) int64
    frag_tri, frag_z, frag_mask : (n,) int32 / float64 / uint64
    ids : (H, W, S) int32
    counters : tuple of int
        Fragments built, fragments kept, most kept at a pixel, most built at a pixel,
        pixels with more than one built, samples covered, samples with a visible surface.
    """
    n_samples = len(offsets)
    buffer = accumulate(xy, tab, valid, opaque, offsets, width, height, exact)
    ids = np.full((height, width, n_samples), -1, np.int32)
    start, kept = [0], []
    for i in range(height):
        for j in range(width):
            surfaces = depth_order(remove_hidden(buffer[i][j], n_samples))
            kept += surfaces
            start.append(len(kept))
            for s in range(n_samples):
                ids[i, j, s] = visible_surface(surfaces, s)
    built = [len(buffer[i][j]) for i in range(height) for j in range(width)]
    counters = (sum(built), len(kept), int(max(np.diff(start), default=0)),
                max(built, default=0), sum(n > 1 for n in built),
                sum(len(f.sample_depth) for row in buffer for lst in row for f in lst),
                int(np.count_nonzero(ids >= 0)))
    return (np.array(start, np.int64), np.array([f.identifier for f in kept], np.int32),
            np.array([f.depth for f in kept], np.float64),
            np.array([f.coverage for f in kept], np.uint64), ids, counters)


def fragment_areas(pixel_start, frag_tri, xy, width) -> np.ndarray:
    """``render.coverage: exact``: each fragment's percent of area coverage as the area of
    its triangle clipped to its pixel (:mod:`renderlab.raster.pixel_area_reference`).

    Returns
    -------
    (n,) float64, in list order.
    """
    from renderlab.raster.pixel_area_reference import pixel_coverage

    out = np.empty(len(frag_tri))
    for p in range(len(pixel_start) - 1):
        i, j = divmod(p, width)
        for k in range(pixel_start[p], pixel_start[p + 1]):
            out[k] = min(1.0, pixel_coverage(xy[frag_tri[k]], i, j))
    return out
