"""The scan-line method as the course states it (section 5.1.4), in plain Python.

This is the readable version, beside the compiled :mod:`.kernel`; both give the same ids,
sample for sample (the method's tests compare them). It is slow (Python loops over every
scan line and sample), so use it on small images::

    renderlab render scene.yaml render.visibility=scanline \\
        render.scanline.implementation=reference image.width=64 image.height=48

The chapter's steps, with each screen-space triangle of
:func:`renderlab.raster.triangles.triangle_list` as one polygon ("surface"):

1. **The edge table**: "coordinate endpoints of each line in the scene, the inverse slope
   of each line, and pointers into the polygon table" (:func:`edge_table`), sorted by
   the edges' first scan line. Horizontal edges cross no scan line and are left out.
2. **The polygon table**: per polygon its plane (here the raster core's edge functions
   and corner depths, :func:`renderlab.raster.core.table_of`, which give its depth at any
   sample) and its in/out **flag**.
3. **The active edge list**, for each scan line (one per distinct sample row ``y = i +
   dy``): the edges crossing it, their x stepped from the scan line before (``x += dx/dy
   * dy``: coherence), "sorted in order of increasing x".
4. **The flags**: walking the list from left to right, a polygon's flag turns on at its
   left edge and off at its right edge. A crossing's x only says near which sample
   column: the sample is the polygon's when the raster core's inside test holds there
   (:func:`renderlab.raster.core.covers`: every edge value positive, or zero on a top-left
   edge), so the samples on an edge go to the polygon the depth buffer gives them to.
5. **Depth only where more than one flag is on**: where one flag is on the surface is
   known and "no depth calculation [is] needed"; where several are, each one's depth is
   computed from its plane (:func:`renderlab.raster.core.depth_at`) and the nearest wins,
   on a tie the polygon listed first (:func:`renderlab.raster.core.nearer`), as in the
   depth buffer.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.core import covers, depth_at, nearer, table_of

__all__ = ["edge_table", "scan"]

_covers, _depth_at, _nearer = covers.py_func, depth_at.py_func, nearer.py_func


def edge_table(tris, valid):
    """Step 1: every non-horizontal edge as ``[y_top, y_bottom, x at y_top, dx/dy,
    polygon]``, sorted by ``y_top`` (raster y grows down the image)."""
    edges = []
    for t in range(len(tris)):
        if not valid[t]:
            continue                               # zero area: not a surface
        for k in range(3):
            (xa, ya), (xb, yb) = sorted([tuple(tris.xy[t, k]), tuple(tris.xy[t, (k + 1) % 3])],
                                        key=lambda c: c[1])
            if ya != yb:
                edges.append([ya, yb, xa, (xb - xa) / (yb - ya), t])
    return sorted(edges, key=lambda e: e[0])


def scan_lines(tris):
    """Every scan line, top to bottom: (pixel row, y, the samples on it)."""
    dys = np.unique(tris.offsets[:, 1])
    return [(i, i + dy, np.flatnonzero(tris.offsets[:, 1] == dy))
            for i in range(tris.height) for dy in dys]


def covered_columns(table, t, crossings, dx, py, width):
    """Step 4 for polygon ``t`` on one sample row: ``(first, one past last)`` of the
    columns whose sample it covers, or None. Its crossings bound where to look (one
    column of margin: the inside test, not the crossing's rounding, decides)."""
    E, TL = table[0], table[1]
    lo = max(0, int(np.floor(min(crossings) - dx)) - 1)
    hi = min(width - 1, int(np.ceil(max(crossings) - dx)) + 1)
    inside = [j for j in range(lo, hi + 1) if _covers(E, TL, t, j + dx, py)[0]]
    return (inside[0], inside[-1] + 1) if inside else None


def nearest(table, flags, px, py):
    """Step 5: the nearest of the polygons whose flags are on, at one sample."""
    E, TL, inva, z = table
    best_z, best_t = np.inf, -1
    for t in sorted(flags):
        _, e0, e1, e2 = _covers(E, TL, t, px, py)
        d = _depth_at(z, inva, t, e0, e1, e2)
        if best_t < 0 or _nearer(d, t, best_z, best_t):
            best_z, best_t = d, t
    return best_t


def scan(tris, row=None):
    """Every sample's visible polygon, scan line by scan line.

    Parameters
    ----------
    tris : TriangleList
    row : int, optional
        The pixel row whose active list is recorded (as the kernel's,
        :func:`renderlab.visibility.scanline.kernel.scan`).

    Returns
    -------
    ids : (H, W, S) int32
        The visible polygon (index into ``tris``) per sample, -1 for none.
    counters : (8,) int64
        Samples covered, depth evaluations, 0 (no rechecks: every depth is exact), spans,
        single-surface samples, overlap samples, scan lines, the largest active list (in
        polygons).
    recorded : tuple or None
        With ``row``: flags on per sample (H, W, S) int32, the active polygons at the
        row's first scan line (n,) int64 and their covered columns (n, 2) int64.
    """
    E, TL, inva, valid, z = table_of(tris)
    table = (E, TL, inva, z)
    h, w, n = tris.height, tris.width, len(tris.offsets)
    ids = np.full((h, w, n), -1, np.int32)
    flags_on = np.zeros((h, w, n), np.int32)
    counters = np.zeros(8, np.int64)
    ael_tri, ael_cols = [], []
    edges, waiting, active, prev_y = edge_table(tris, valid), 0, [], 0.0
    for i, y, row_samples in scan_lines(tris):
        # step 3: the active edge list at this scan line
        for edge in active:
            edge[2] += edge[3] * (y - prev_y)      # coherence: x += dx/dy per step
        while waiting < len(edges) and edges[waiting][0] <= y:
            ya, _, xa, inv_slope, t = edges[waiting]
            active.append([ya, edges[waiting][1], xa + (y - ya) * inv_slope, inv_slope, t])
            waiting += 1
        active = sorted((e for e in active if e[1] >= y), key=lambda e: e[2])
        prev_y = y
        counters[6] += 1
        crossings = {}                              # polygon -> x of its edges here
        for edge in active:
            crossings.setdefault(edge[4], []).append(edge[2])
        counters[7] = max(counters[7], len(crossings))
        for s in row_samples:
            dx = tris.offsets[s, 0]
            # step 4: each polygon's flag turns on and off at these columns
            turns = {}
            for t, xs in crossings.items():
                cols = covered_columns(table, t, xs, dx, y, w)
                if row == i and y == i + tris.offsets[:, 1].min() and s == row_samples[0]:
                    ael_tri.append(t)
                    ael_cols.append(cols or (-1, -1))
                if cols is not None:
                    turns.setdefault(cols[0], []).append((t, True))
                    turns.setdefault(cols[1], []).append((t, False))
                    counters[0] += cols[1] - cols[0]
            flags = set()
            columns = sorted(turns)
            for c, next_c in zip(columns, columns[1:]):
                for t, on in turns[c]:
                    (flags.add if on else flags.discard)(t)
                if not flags:
                    continue                        # background
                counters[3] += 1
                flags_on[i, c:next_c, s] = len(flags)
                if len(flags) == 1:                 # one flag on: no depth needed
                    ids[i, c:next_c, s] = next(iter(flags))
                    counters[4] += next_c - c
                    continue
                counters[5] += next_c - c           # step 5: depth where flags overlap
                for j in range(c, next_c):
                    ids[i, j, s] = nearest(table, flags, j + dx, y)
                    counters[1] += len(flags)
    recorded = None
    if row is not None:
        recorded = (flags_on, np.array(ael_tri, np.int64),
                    np.array(ael_cols, np.int64).reshape(-1, 2))
    return ids, counters, recorded
