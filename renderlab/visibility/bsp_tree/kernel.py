"""The fast path of the BSP tree: the same traversal and painting as :mod:`.reference`,
compiled, the painting parallel over bands of image rows.

Per view: :func:`back_to_front` walks the tree (:mod:`.tree`) into the painting order of
its nodes; :func:`paint_items` lists, in that order, every piece's listed triangles (the
face's triangles after culling and clipping) with the piece's cuts carried to their
corners; :func:`paint` paints them band by band. Every band walks all the items touching
it in order, so the result at a sample is the one a sequential painter leaves: the last
piece covering it, or, among the coplanar pieces of one node, the nearest by the raster
core's depth (first listed on ties), as the depth buffer decides them.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.core import covers, depth_at, nearer
from renderlab.raster.setup import sample_bbox
from renderlab.visibility.bsp_tree.tree import cut_corners, cut_value, eye_in_front

__all__ = ["back_to_front", "paint_items", "paint", "BAND_H"]

#: Rows per band of the parallel paint: enough bands for every thread, few enough that
#: the items crossing a band boundary are not walked many times.
BAND_H = 8
#: Span narrowing: a bound on the relative round-off of an edge or cut value as the exact
#: tests compute it (a few float64 roundings, ~1e-15; kept far above), and the largest
#: crossing uncertainty, in pixels, worth narrowing with.
_ROUND = 1e-12
_SPAN_ERR = 1e6


@njit(cache=True)
def back_to_front(node_face, node_front, node_back, normals, origins, eye, forward,
                  perspective, order):
    """The painting order of the nodes, farthest from the eye first.

    Parameters
    ----------
    node_face, node_front, node_back : (N,) int32
        The tree (:class:`~renderlab.visibility.bsp_tree.tree.BspTree`).
    normals, origins : (nf, 3) float64
        The face planes.
    eye, forward : (3,) float64
    perspective : bool
    order : (N,) int32
        Out: node ids in painting order.

    Returns
    -------
    int
        Nodes written (all of them).
    """
    n = node_face.shape[0]
    if n == 0:
        return 0
    # entries: node + 1 to open it, -(node + 1) to paint it; opening pushes three, so
    # a depth-first walk holds at most two waiting entries per level
    stack = np.empty(2 * n + 3, np.int64)
    stack[0] = 1
    top = 1
    k = 0
    while top > 0:
        top -= 1
        e = stack[top]
        if e < 0:
            order[k] = -e - 1
            k += 1
            continue
        node = e - 1
        f = node_face[node]
        front_first = False
        if f >= 0:
            front_first = not eye_in_front(normals[f, 0], normals[f, 1], normals[f, 2],
                                           origins[f, 0], origins[f, 1], origins[f, 2],
                                           eye, forward, perspective)
        near = node_back[node] if front_first else node_front[node]
        far = node_front[node] if front_first else node_back[node]
        # pushed in reverse: the far subtree is opened first
        if near >= 0:
            stack[top] = near + 1
            top += 1
        stack[top] = -(node + 1)
        top += 1
        if far >= 0:
            stack[top] = far + 1
            top += 1
    return k


@njit(cache=True)
def paint_items(order, node_first, node_count, node_pieces, piece_face, piece_cut, cut_d,
                cut_front, cut_parent, face_start, valid, bary, invw):
    """The painting list: (listed triangle, step) of every piece in order, and its cuts.

    Parameters
    ----------
    order : (N,) int32
        From :func:`back_to_front`; ``step`` is the position of a piece's node in it.
    node_first, node_count, node_pieces, piece_face, piece_cut, cut_d, cut_front,
    cut_parent :
        The tree.
    face_start : (nf + 1,) int64
        Face f's listed triangles are ``face_start[f]:face_start[f + 1]``.
    valid : (m,) bool
        Listed triangles that cover samples (the raster core's table).
    bary : (m, 3, 3) float64
    invw : (m, 3) float64
        The listed triangles' corner barycentrics in their face and 1/w.

    Returns
    -------
    tri, step : (n_items,) int32
    cut_start : (n_items + 1,) int64
        Item k's cuts are ``cut_start[k]:cut_start[k + 1]`` of:
    cut_y : (n_cuts, 3) float64
        Each cut at the triangle's corners (:func:`~.tree.cut_corners`).
    cut_side : (n_cuts,) bool
        The side the piece is on (value >= 0 for the front side).
    """
    n_items = 0
    n_cuts = 0
    for g in range(order.shape[0]):
        node = order[g]
        for q in range(node_first[node], node_first[node] + node_count[node]):
            p = node_pieces[q]
            f = piece_face[p]
            depth = 0
            c = piece_cut[p]
            while c >= 0:
                depth += 1
                c = cut_parent[c]
            for t in range(face_start[f], face_start[f + 1]):
                if valid[t]:
                    n_items += 1
                    n_cuts += depth
    tri = np.empty(n_items, np.int32)
    step = np.empty(n_items, np.int32)
    cut_start = np.empty(n_items + 1, np.int64)
    cut_y = np.empty((n_cuts, 3), np.float64)
    cut_side = np.empty(n_cuts, np.bool_)
    k = 0
    m = 0
    cut_start[0] = 0
    for g in range(order.shape[0]):
        node = order[g]
        for q in range(node_first[node], node_first[node] + node_count[node]):
            p = node_pieces[q]
            f = piece_face[p]
            for t in range(face_start[f], face_start[f + 1]):
                if not valid[t]:
                    continue
                tri[k] = t
                step[k] = g
                c = piece_cut[p]
                while c >= 0:
                    y0, y1, y2 = cut_corners(bary, invw, t, cut_d[c, 0], cut_d[c, 1],
                                             cut_d[c, 2])
                    cut_y[m, 0], cut_y[m, 1], cut_y[m, 2] = y0, y1, y2
                    cut_side[m] = cut_front[c]
                    m += 1
                    c = cut_parent[c]
                k += 1
                cut_start[k] = m
    return tri, step, cut_start, cut_y, cut_side


@njit(cache=True)
def _bands(tri, xy, offsets, width, height, band_h):
    """Each item's sample box (i0, i1, j0, j1) and the items of each band, in order."""
    n = tri.shape[0]
    box = np.empty((n, 4), np.int64)
    nb = (height + band_h - 1) // band_h
    count = np.zeros(nb + 1, np.int64)
    oxmin, oxmax = offsets[:, 0].min(), offsets[:, 0].max()
    oymin, oymax = offsets[:, 1].min(), offsets[:, 1].max()
    for k in range(n):
        t = tri[k]
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        i0, i1, j0, j1 = sample_bbox(min(x0, min(x1, x2)), max(x0, max(x1, x2)),
                                     min(y0, min(y1, y2)), max(y0, max(y1, y2)),
                                     oxmin, oxmax, oymin, oymax, width, height)
        box[k, 0], box[k, 1], box[k, 2], box[k, 3] = i0, i1, j0, j1
        if i0 <= i1 and j0 <= j1:
            for b in range(i0 // band_h, i1 // band_h + 1):
                count[b + 1] += 1
    for b in range(nb):
        count[b + 1] += count[b]
    items = np.empty(count[nb], np.int64)
    pos = count[:nb].copy()
    for k in range(n):
        if box[k, 0] <= box[k, 1] and box[k, 2] <= box[k, 3]:
            for b in range(box[k, 0] // band_h, box[k, 1] // band_h + 1):
                items[pos[b]] = k
                pos[b] += 1
    return box, count, items


@njit(cache=True)
def _narrow(c0, b, bmag, err, keep_positive, dxs, jl, jr):
    """Narrow the columns [jl, jr] of a sample row to where ``f(px) = c0 - b px`` may be
    >= 0 (``keep_positive``) or <= 0.

    Only a speed-up: the exact tests still decide every sample. ``err`` bounds the
    round-off of f as those tests compute it and ``bmag`` that of the slope (the sum of
    its terms' magnitudes); the crossing is moved out by the error they make in it plus
    one pixel, and left alone where that is not small.
    """
    if b == 0.0:
        return jl, jr
    x = c0 / b
    u = (err + _ROUND * abs(x) * bmag) / abs(b) + 1.0
    if not (u < _SPAN_ERR):
        return jl, jr
    if (b > 0.0) == keep_positive:
        # kept for px <= x
        xr = x + u - dxs
        if xr < jr:
            jr = int(np.floor(xr)) if xr > jl - 1.0 else jl - 1
    else:
        xl = x - u - dxs
        if xl > jl:
            jl = int(np.ceil(xl)) if xl < jr + 1.0 else jr + 1
    return jl, jr


@njit(cache=True, parallel=True)
def _paint_bands(E, TL, inva, z, offsets, width, height, band_h, tri, step, cut_start,
                 cut_y, cut_side, box, band_ptr, items, ids, rank, counts):
    S = offsets.shape[0]
    nb = band_ptr.shape[0] - 1
    for b in prange(nb):
        r0 = b * band_h
        r1 = min(height, r0 + band_h) - 1
        # which painting step left each sample of the band (the coplanar tie rule)
        painted = np.full((r1 - r0 + 1, width, S), -1, np.int32)
        for i in range(r0, r1 + 1):
            for j in range(width):
                for s in range(S):
                    ids[i, j, s] = -1
        writes = 0
        ties = 0
        for q in range(band_ptr[b], band_ptr[b + 1]):
            k = items[q]
            t = tri[k]
            g = step[k]
            c0, c1 = cut_start[k], cut_start[k + 1]
            xmax = max(abs(box[k, 2]), abs(box[k, 3])) + 1.0
            for i in range(max(box[k, 0], r0), min(box[k, 1], r1) + 1):
                for s in range(S):
                    py = i + offsets[s, 1]
                    dxs = offsets[s, 0]
                    jl, jr = box[k, 2], box[k, 3]
                    # the row's span inside the triangle's edges and on the piece's side of
                    # each of its cuts (edge e: e(px) = er - B (px - ox))
                    for e in range(3):
                        a_, b_, ox, oy = E[t, e, 0], E[t, e, 1], E[t, e, 2], E[t, e, 3]
                        er = a_ * (py - oy)
                        err = _ROUND * (abs(er) + abs(b_) * (xmax + abs(ox)))
                        jl, jr = _narrow(er + b_ * ox, b_, abs(b_), err, True, dxs, jl, jr)
                    for c in range(c0, c1):
                        cc = 0.0
                        cb = 0.0
                        bmag = 0.0
                        err = 0.0
                        for e in range(3):
                            y = cut_y[c, e]
                            a_, b_, ox, oy = E[t, e, 0], E[t, e, 1], E[t, e, 2], E[t, e, 3]
                            er = a_ * (py - oy)
                            cc += y * (er + b_ * ox)
                            cb += y * b_
                            bmag += abs(y * b_)
                            err += abs(y) * (abs(er) + abs(b_) * (xmax + abs(ox)))
                        jl, jr = _narrow(cc, cb, bmag, _ROUND * err, cut_side[c], dxs, jl,
                                         jr)
                    li = i - r0
                    for j in range(jl, jr + 1):
                        px = j + dxs
                        inside, e0, e1, e2 = covers(E, TL, t, px, py)
                        if not inside:
                            continue
                        on = True
                        for c in range(c0, c1):
                            v = cut_value(e0, e1, e2, cut_y[c, 0], cut_y[c, 1], cut_y[c, 2])
                            if (v >= 0.0) != cut_side[c]:
                                on = False
                                break
                        if not on:
                            continue        # another piece of the face
                        if painted[li, j, s] == g:
                            # a coplanar piece of this node is there: the depth buffer's
                            # rule between them
                            ties += 1
                            u = ids[i, j, s]
                            _, f0, f1, f2 = covers(E, TL, u, px, py)
                            if not nearer(depth_at(z, inva, t, e0, e1, e2), t,
                                          depth_at(z, inva, u, f0, f1, f2), u):
                                continue
                        ids[i, j, s] = t
                        painted[li, j, s] = g
                        writes += 1
        if rank.shape[0] > 0:
            for i in range(r0, r1 + 1):
                for j in range(width):
                    rank[i, j] = painted[i - r0, j, 0]
        counts[b, 0] = writes
        counts[b, 1] = ties


def paint(E, TL, inva, z, offsets, width, height, tri, step, cut_start, cut_y, cut_side,
          xy, ids, rank):
    """Paint the items in order into ``ids``.

    Parameters
    ----------
    E, TL, inva :
        The raster core's triangle table (:func:`renderlab.raster.core.triangle_table`).
    z : (m, 3) float64
        NDC z of the listed triangles' corners.
    offsets : (S, 2) float64
    width, height : int
    tri, step, cut_start, cut_y, cut_side :
        From :func:`paint_items`.
    xy : (m, 3, 2) float64
        Raster corners of the listed triangles (their sample boxes).
    ids : (H, W, S) int32
        Out: the listed triangle each sample shows, -1 for none.
    rank : (H, W) int32 or (0, 0)
        Out when not empty: the painting step that left sample 0 of each pixel, -1 none.

    Returns
    -------
    writes, ties : int
        Samples painted, and paints onto a sample a coplanar piece of the same node had
        painted (settled by depth).
    """
    box, band_ptr, items = _bands(tri, xy, offsets, width, height, BAND_H)
    counts = np.zeros((len(band_ptr) - 1, 2), np.int64)
    _paint_bands(E, TL, inva, z, offsets, width, height, BAND_H, tri, step, cut_start,
                 cut_y, cut_side, box, band_ptr, items, ids, rank, counts)
    return int(counts[:, 0].sum()), int(counts[:, 1].sum())


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
