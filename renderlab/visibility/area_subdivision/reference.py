"""Warnock's area subdivision as the chapter states it (course section 5.1,
"Area-Subdivision Method"), in plain Python and numpy.

This is the readable version, beside the compiled :mod:`.kernel`; both give the same ids,
sample for sample (the method tests compare them). It is slow, so use it on small images::

    renderlab render scene.yaml render.visibility=area_subdivision \\
        render.area_subdivision.implementation=reference image.width=64 image.height=48

The chapter's method, step by step (:func:`subdivide_area`):

1. "Divide the total viewing area into smaller and smaller rectangles until each small
   area is the projection of part of a single visible surface or no surface at all."
   The first area is the whole image; an area is a rectangle of pixels, and what a surface
   covers of it is the set of its samples inside the surface (:func:`coverage`: the raster
   core's inside test, every edge value > 0 or == 0 on a top-left edge).
2. "There are four possible relationships that a surface can have with a specified area
   boundary" (:func:`relationship`): a **surrounding surface** "completely encloses the
   area" (covers every sample of it); an **overlapping surface** "is partly inside and
   partly outside the area"; an **inside surface** "is completely inside the area" (covers
   no sample outside it); an **outside surface** "is completely outside the area" (covers
   no sample of it).
3. "No further subdivisions of a specified area are needed if one of the following
   conditions is true":

   - "All surfaces are outside surfaces with respect to the area": the background;
   - "Only one inside, overlapping or surrounding surface is in the area": the samples it
     covers show it, the others the background;
   - "A surrounding surface obscures all other surfaces within the area boundaries"
     (:func:`obscures`): its greatest depth over the area is nearer than every other
     surface's least depth there (depths at the area's samples, so the test is exact).
4. Otherwise "successively divide the area into four equal parts" (:func:`four_parts`)
   and decide each part with the surfaces not outside the area, "until they are reduced
   to the size of a single pixel", where the nearest surface at each sample decides
   (:func:`nearest_at_samples`; on equal depth the surface listed first, as the depth
   buffer keeps the first drawn).

Depth at a sample is the raster core's (:func:`renderlab.raster.core.depth_at`: the edge
values weighting the corners' NDC z), so every decision is the depth buffer's own.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.core import table_of

__all__ = ["coverage", "relationship", "obscures", "obscuring_surface", "four_parts",
           "nearest_at_samples", "subdivide_area", "subdivide"]

#: The stopping tests in the chapter's order, then the pixel size: the index of each in
#: ``STOP_CONDITIONS`` (the recorded ``leaf_cond``).
ALL_OUTSIDE, ONLY_ONE, OBSCURES, PIXEL = 0, 1, 2, 3


def coverage(table, t, px, py):
    """Which of the sample points ``(px, py)`` surface ``t`` covers, and its depth there.

    Parameters
    ----------
    table : tuple
        ``(E, TL, inva, z)``: the raster core's triangle table and the corners' NDC z.
    t : int
    px, py : arrays of float64, broadcast together
        Sample coordinates (raster x, raster y down).

    Returns
    -------
    inside : bool array
    depth : float64 array
        NDC depth (smaller is nearer), meaningful where ``inside``.
    """
    E, TL, inva, z = table
    e = [E[t, k, 0] * (py - E[t, k, 3]) - E[t, k, 1] * (px - E[t, k, 2]) for k in range(3)]
    inside = np.logical_and.reduce([(e[k] > 0.0) | ((e[k] == 0.0) & TL[t, k])
                                    for k in range(3)])
    depth = (e[0] * z[t, 0] + e[1] * z[t, 1] + e[2] * z[t, 2]) * inva[t]
    return inside, depth


def relationship(covered_here, covered_anywhere):
    """The chapter's relationship of a surface to an area.

    ``covered_here``: which samples of the area it covers (bool array);
    ``covered_anywhere``: how many samples of the whole image it covers.
    """
    n = int(covered_here.sum())
    if n == 0:
        return "outside"
    if n == covered_here.size:
        return "surrounding"
    if n == covered_anywhere:
        return "inside"
    return "overlapping"


def obscures(s, surfaces, inside, depth):
    """Whether surrounding surface ``s`` obscures every other one of ``surfaces`` over the
    area: its greatest depth nearer than each other's least depth where it covers the area
    (``inside[t]``, ``depth[t]``: the area's samples)."""
    farthest = depth[s].max()
    return all(farthest < depth[t][inside[t]].min() for t in surfaces if t != s)


def obscuring_surface(surfaces, kind, inside, depth):
    """The surrounding surface that obscures all the others in the area, or None."""
    return next((s for s in surfaces
                 if kind[s] == "surrounding" and obscures(s, surfaces, inside, depth)), None)


def four_parts(i0, i1, j0, j1):
    """The area's four equal parts (row-major), the upper and left halves taking the extra
    row or column of an odd side; a side of one pixel is not split (two parts)."""
    im, jm = (i0 + i1) // 2, (j0 + j1) // 2
    rows = [(i0, im), (im + 1, i1)] if i1 > i0 else [(i0, i1)]
    cols = [(j0, jm), (jm + 1, j1)] if j1 > j0 else [(j0, j1)]
    return [(a0, a1, b0, b1) for a0, a1 in rows for b0, b1 in cols]


def nearest_at_samples(surfaces, inside, depth):
    """At a single pixel: each sample's nearest covering surface (-1 for none); on equal
    depth the one listed first (``surfaces`` ascending)."""
    n_samples = inside[surfaces[0]].size if surfaces else 0
    best = np.full(n_samples, -1, np.int32)
    for k in range(n_samples):
        nearest = np.inf
        for t in surfaces:
            d = depth[t].flat[k]
            if inside[t].flat[k] and d < nearest:
                nearest, best[k] = d, t
    return best


def subdivide_area(area, surfaces, scene, out):
    """Decide one area: its stopping tests, else its four parts, recursively.

    Parameters
    ----------
    area : tuple of int
        ``(i0, i1, j0, j1)``: pixel rows and columns, inclusive.
    surfaces : list of int
        The listed triangles not outside the parent area, ascending.
    scene : dict
        ``table``, ``offsets`` (S, 2) and ``covered_anywhere`` (m,) int (samples of the
        whole image each surface covers).
    out : dict
        ``ids`` (H, W, S) int32 (filled), ``counters`` (6,) int64 (areas visited, stopped
        by each test in order, subdivided), ``leaf_at`` / ``leaf_cond`` (H, W) maps of the
        quadtree's leaves, or None.
    """
    i0, i1, j0, j1 = area
    offsets = scene["offsets"]
    px = np.arange(j0, j1 + 1)[None, :, None] + offsets[:, 0]
    py = np.arange(i0, i1 + 1)[:, None, None] + offsets[:, 1]
    inside, depth, kind = {}, {}, {}
    for t in surfaces:
        inside[t], depth[t] = coverage(scene["table"], t, px, py)
        kind[t] = relationship(inside[t], scene["covered_anywhere"][t])
    present = [t for t in surfaces if kind[t] != "outside"]
    ids = out["ids"][i0:i1 + 1, j0:j1 + 1]
    out["counters"][0] += 1
    if not present:                             # all surfaces outside: the background
        stop = ALL_OUTSIDE
    elif len(present) == 1:                     # only one surface in the area
        stop = ONLY_ONE
        ids[inside[present[0]]] = present[0]
    elif (front := obscuring_surface(present, kind, inside, depth)) is not None:
        stop = OBSCURES                         # a surrounding surface obscures the rest
        ids[...] = front
    elif i0 == i1 and j0 == j1:                 # a single pixel: the nearest at each sample
        stop = PIXEL
        ids[0, 0] = nearest_at_samples(present, inside, depth)
    else:                                       # four equal parts
        out["counters"][5] += 1
        for part in four_parts(i0, i1, j0, j1):
            subdivide_area(part, present, scene, out)
        return
    out["counters"][1 + stop] += 1
    if out["leaf_at"] is not None:
        out["leaf_at"][i0:i1 + 1, j0:j1 + 1] = i0 * out["leaf_at"].shape[1] + j0
        out["leaf_cond"][i0:i1 + 1, j0:j1 + 1] = stop


def subdivide(tris, record: bool = False):
    """Warnock's subdivision of a triangle list, from the whole image.

    Returns
    -------
    ids : (H, W, S) int32
        Listed triangle per sample, -1 for the background.
    counters : (6,) int64
        Areas visited, stopped by each test (all outside, one surface, a surrounding one
        obscuring, a pixel), subdivided.
    leaf_at, leaf_cond : (H, W) int32, (H, W) int8
        The quadtree's leaves (top-left pixel ``i0 * W + j0`` of the leaf holding each
        pixel, and the index of the test that ended it); (0, 0) without ``record``.
    """
    h, w, s = tris.height, tris.width, len(tris.offsets)
    E, TL, inva, _, z = table_of(tris)
    table = (E, TL, inva, z)
    px = np.arange(w)[None, :, None] + tris.offsets[:, 0]
    py = np.arange(h)[:, None, None] + tris.offsets[:, 1]
    covered_anywhere = [int(coverage(table, t, px, py)[0].sum()) for t in range(len(tris))]
    out = {"ids": np.full((h, w, s), -1, np.int32), "counters": np.zeros(6, np.int64),
           "leaf_at": np.full((h, w), -1, np.int32) if record else None,
           "leaf_cond": np.full((h, w), -1, np.int8) if record else None}
    if h * w:
        scene = {"table": table, "offsets": tris.offsets, "covered_anywhere": covered_anywhere}
        subdivide_area((0, h - 1, 0, w - 1), list(range(len(tris))), scene, out)
    if not record:
        out["leaf_at"] = np.full((0, 0), -1, np.int32)
        out["leaf_cond"] = np.full((0, 0), -1, np.int8)
    return out["ids"], out["counters"], out["leaf_at"], out["leaf_cond"]
