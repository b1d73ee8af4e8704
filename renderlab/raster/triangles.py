"""A flat list of screen-space triangles, and FragmentBuffers from per-sample triangle ids.

For the visible-surface methods that are not the depth buffer (scan-line, depth sort, area
subdivision, A-buffer): they decide *which* triangle each sample sees from this list, and
:func:`fragments_from_ids` computes the depth and perspective-correct barycentrics of that
triangle at the sample exactly as the depth buffer does, so every method's FragmentBuffer
is directly comparable and every shading method works with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.setup import DRAW, prepare

__all__ = ["TriangleList", "triangle_list", "fragments_from_ids", "fragments_at_points"]


@dataclass(frozen=True)
class TriangleList:
    """Drawable triangles after culling and clipping, in submission order.

    Attributes
    ----------
    face : (m,) int32
        Original face (``Geometry.faces`` index) of each triangle; a face clipped into
        several pieces appears once per piece, pieces adjacent.
    xy : (m, 3, 2) float64
        Raster x (column), raster y (row, down) of the corners.
    z : (m, 3) float64
        NDC z of the corners (screen-affine; smaller is nearer).
    invw : (m, 3) float64
        1 / w of the corners (perspective-correct interpolation weights).
    depth : (m, 3) float64
        View depth of the corners (along the camera's forward axis).
    bary : (m, 3, 3) float64
        Barycentric coordinates of each corner in the original face (identity rows for
        faces that were not clipped).
    width, height : int
    offsets : (S, 2) float64
        Sample offsets within a pixel.
    stats : dict
        Setup counters (triangles_in, culled, rejected, clipped, ...).
    """

    face: np.ndarray
    xy: np.ndarray
    z: np.ndarray
    invw: np.ndarray
    depth: np.ndarray
    bary: np.ndarray
    width: int
    height: int
    offsets: np.ndarray
    stats: dict

    def __len__(self) -> int:
        return len(self.face)


def triangle_list(geometry, camera, front_mask=None, samples: int = 1,
                  pattern: str = "grid") -> TriangleList:
    """Project, cull and clip ``geometry`` (the depth buffer's own setup) into a flat list.

    Parameters
    ----------
    geometry : Geometry
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces kept by back-face detection; None keeps all.
    samples : int
    pattern : {"grid", "stratified", "halton"}
        :func:`renderlab.raster.samples.sample_offsets`.

    Returns
    -------
    TriangleList
    """
    st = prepare(geometry, camera, front_mask, samples, pattern)
    drawn = np.flatnonzero(st.status == DRAW).astype(np.int32)
    sub = np.flatnonzero(st.sub_status == DRAW)
    face = np.concatenate([drawn, st.sub_face[sub]]).astype(np.int32)
    order = np.argsort(face, kind="stable")
    m = len(order)
    xy = np.empty((m, 3, 2))
    z = np.empty((m, 3))
    invw = np.empty((m, 3))
    depth = np.empty((m, 3))
    bary = np.empty((m, 3, 3))
    if m:
        _flatten(order, drawn, st.faces, np.ascontiguousarray(st.scr, np.float64),
                 np.ascontiguousarray(st.attr, np.float64), sub, st.sub_scr, st.sub_attr,
                 st.sub_bary, xy, z, invw, depth, bary)
    return TriangleList(face=np.ascontiguousarray(face[order]), xy=xy, z=z, invw=invw,
                        depth=depth, bary=bary, width=st.width, height=st.height,
                        offsets=st.offsets, stats=dict(st.stats))


@njit(cache=True, parallel=True)
def _flatten(order, drawn, faces, scr, attr, sub, sub_scr, sub_attr, sub_bary, xy, z, invw,
             depth, bary):
    """Fill the TriangleList fields in face order: row ``r`` is drawn face
    ``drawn[order[r]]`` (its corners from the per-vertex ``scr``, ``attr``, identity
    barycentrics) or clipped piece ``sub[order[r] - len(drawn)]`` (one gather, in place of
    numpy's fancy indexing and concatenation; the values are copies)."""
    nd = drawn.shape[0]
    for r in prange(order.shape[0]):
        k = order[r]
        if k < nd:
            f = drawn[k]
            for c in range(3):
                v = faces[f, c]
                xy[r, c, 0] = scr[v, 0]
                xy[r, c, 1] = scr[v, 1]
                z[r, c] = scr[v, 2]
                invw[r, c] = attr[v, 0]
                depth[r, c] = attr[v, 1]
                for e in range(3):
                    bary[r, c, e] = 1.0 if e == c else 0.0
        else:
            q = sub[k - nd]
            for c in range(3):
                xy[r, c, 0] = sub_scr[q, c, 0]
                xy[r, c, 1] = sub_scr[q, c, 1]
                z[r, c] = sub_scr[q, c, 2]
                invw[r, c] = sub_attr[q, c, 0]
                depth[r, c] = sub_attr[q, c, 1]
                for e in range(3):
                    bary[r, c, e] = sub_bary[q, c, e]


# Per-triangle set-up of :func:`_resolve_rows`, one row of ``_NSETUP`` float64 per triangle:
# x0, y0, x1 - x0, y1 - y0, x2 - x0, y2 - y0, doubled area, invw (3), depth (3), bary
# column 1 of the three corners (3), bary column 2 (3). The same operations on the same
# operands as :func:`_resolve_ids` computes per sample, so the results are bitwise equal.
_NSETUP = 19


@njit(cache=True, parallel=True)
def _setup_rows(xy, invw, depth, bary, rows):
    for t in prange(xy.shape[0]):
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        rows[t, 0] = x0
        rows[t, 1] = y0
        rows[t, 2] = x1 - x0
        rows[t, 3] = y1 - y0
        rows[t, 4] = x2 - x0
        rows[t, 5] = y2 - y0
        rows[t, 6] = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
        for c in range(3):
            rows[t, 7 + c] = invw[t, c]
            rows[t, 10 + c] = depth[t, c]
            rows[t, 13 + c] = bary[t, c, 1]
            rows[t, 16 + c] = bary[t, c, 2]


@njit(cache=True)
def _perspective_weights(px, py, x0, y0, ux, uy, vx, vy, area, w0, w1, w2):
    """Perspective-correct barycentrics at ``(px, py)`` of the triangle with corner
    ``(x0, y0)``, edges ``u = p1 - p0`` and ``v = p2 - p0``, doubled area ``area`` and
    corner weights ``1/w``: the screen barycentrics weighted by ``1/w``, renormalized."""
    l1 = ((px - x0) * vy - (py - y0) * vx) / area
    l2 = (ux * (py - y0) - uy * (px - x0)) / area
    l0 = 1.0 - l1 - l2
    m0, m1, m2 = l0 * w0, l1 * w1, l2 * w2
    norm = m0 + m1 + m2
    return m0 / norm, m1 / norm, m2 / norm


@njit(cache=True)
def _write_sample(prim, zout, bout, i, j, k, f, m, d0, d1, d2, u0, u1, u2, v0, v1, v2):
    """Store face ``f``, its depth and original-face barycentrics at sample (i, j, k),
    interpolated with the weights ``m`` from the corners' depths ``d`` and barycentrics
    ``u`` (column 1) and ``v`` (column 2); ``f < 0``: no surface."""
    if f < 0:
        prim[i, j, k] = -1
        zout[i, j, k] = np.inf
        bout[i, j, k, 0] = 0.0
        bout[i, j, k, 1] = 0.0
        return
    prim[i, j, k] = f
    zout[i, j, k] = m[0] * d0 + m[1] * d1 + m[2] * d2
    bout[i, j, k, 0] = m[0] * u0 + m[1] * u1 + m[2] * u2
    bout[i, j, k, 1] = m[0] * v0 + m[1] * v1 + m[2] * v2


@njit(cache=True, parallel=True, error_model="numpy")
def _resolve_rows(ids, rows, face, offsets, prim, zout, bout):
    """:func:`_resolve_ids` from the set-up rows of :func:`_setup_rows` (one contiguous
    row per triangle, no per-sample set-up; bitwise the same results). Numpy's error
    model: no zero-division check per division (the areas of drawable triangles and the
    perspective weights of their samples are never zero)."""
    h, w, s = ids.shape
    for i in prange(h):
        for j in range(w):
            for k in range(s):
                t = ids[i, j, k]
                if t < 0:
                    _write_sample(prim, zout, bout, i, j, k, -1, (0.0, 0.0, 0.0), 0.0, 0.0,
                                  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
                    continue
                r = rows[t]
                m = _perspective_weights(j + offsets[k, 0], i + offsets[k, 1], r[0], r[1],
                                         r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9])
                _write_sample(prim, zout, bout, i, j, k, face[t], m, r[10], r[11], r[12],
                              r[13], r[14], r[15], r[16], r[17], r[18])


@njit(cache=True, parallel=True)
def _resolve_ids(ids, face, xy, invw, depth, bary, offsets, prim, zout, bout):
    """Depth and barycentrics of each sample's triangle, set up per sample."""
    h, w, s = ids.shape
    for i in prange(h):
        for j in range(w):
            for k in range(s):
                t = ids[i, j, k]
                f = face[t] if t >= 0 else -1
                q = max(t, 0)       # any row: nothing is read from it when t < 0
                x0, y0 = xy[q, 0, 0], xy[q, 0, 1]
                ux, uy = xy[q, 1, 0] - x0, xy[q, 1, 1] - y0
                vx, vy = xy[q, 2, 0] - x0, xy[q, 2, 1] - y0
                m = (0.0, 0.0, 0.0)
                if t >= 0:
                    m = _perspective_weights(j + offsets[k, 0], i + offsets[k, 1], x0, y0,
                                             ux, uy, vx, vy, ux * vy - uy * vx, invw[t, 0],
                                             invw[t, 1], invw[t, 2])
                _write_sample(prim, zout, bout, i, j, k, f, m, depth[q, 0], depth[q, 1],
                              depth[q, 2], bary[q, 0, 1], bary[q, 1, 1], bary[q, 2, 1],
                              bary[q, 0, 2], bary[q, 1, 2], bary[q, 2, 2])


@njit(cache=True, parallel=True)
def _resolve_points(tri, px, py, face, xy, invw, depth, bary, prim, zout, bout):
    """:func:`_resolve_ids` at arbitrary raster points: point ``q`` on triangle
    ``tri[q]``, written at (0, q, 0)."""
    for q in prange(tri.shape[0]):
        t = tri[q]
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        ux, uy = xy[t, 1, 0] - x0, xy[t, 1, 1] - y0
        vx, vy = xy[t, 2, 0] - x0, xy[t, 2, 1] - y0
        m = _perspective_weights(px[q], py[q], x0, y0, ux, uy, vx, vy, ux * vy - uy * vx,
                                 invw[t, 0], invw[t, 1], invw[t, 2])
        _write_sample(prim, zout, bout, 0, q, 0, face[t], m, depth[t, 0], depth[t, 1],
                      depth[t, 2], bary[t, 0, 1], bary[t, 1, 1], bary[t, 2, 1],
                      bary[t, 0, 2], bary[t, 1, 2], bary[t, 2, 2])


def fragments_at_points(tris: TriangleList, tri: np.ndarray, px: np.ndarray, py: np.ndarray):
    """Face, view depth and barycentrics of triangles at raster points (not samples).

    Parameters
    ----------
    tris : TriangleList
    tri : (n,) int32
        Index into ``tris`` of each point's triangle.
    px, py : (n,) float64
        Raster x (column), raster y (row) of each point.

    Returns
    -------
    prim : (n,) int32
    depth : (n,) float32
    bary : (n, 2) float32
        As :func:`fragments_from_ids` computes them at a sample.
    """
    n = len(tri)
    prim = np.empty((1, n, 1), np.int32)
    zout = np.empty((1, n, 1), np.float32)
    bout = np.empty((1, n, 1, 2), np.float32)
    if n:
        _resolve_points(np.ascontiguousarray(tri, np.int32), np.ascontiguousarray(px, np.float64),
                        np.ascontiguousarray(py, np.float64), tris.face, tris.xy, tris.invw,
                        tris.depth, tris.bary, prim, zout, bout)
    return prim[0, :, 0], zout[0, :, 0], bout[0, :, 0]


def fragments_from_ids(tris: TriangleList, ids: np.ndarray, stats: dict | None = None,
                       lists=None, *, reuse_ids: bool = False, out=None) -> FragmentBuffer:
    """FragmentBuffer from the visible triangle of every sample.

    Parameters
    ----------
    tris : TriangleList
    ids : (H, W, S) int32
        Index into ``tris`` of the triangle each sample sees; -1 for none.
    stats : dict, optional
        Method counters, merged over the setup's.
    lists : FragmentLists, optional
        Per-pixel fragment lists, from a method that produces them (the A-buffer).
    reuse_ids : bool
        ``ids`` is the caller's scratch: when it is C-contiguous int32 its storage becomes
        ``prim`` (overwritten in place; each sample's id is read before its face is
        written), which saves a fresh (H, W, S) allocation and its first-touch page faults.
    out : (prim, depth, bary), optional
        C-contiguous (H, W, S) int32, (H, W, S) float32 and (H, W, S, 2) float32 arrays to
        write into (the A-buffer's compositing: one layer of its stacked buffers); they
        become the FragmentBuffer's. Not with ``reuse_ids``.

    Returns
    -------
    FragmentBuffer
        ``prim`` the original face, ``depth`` view depth, ``bary`` (b1, b2) in the original
        face, perspective-correct.
    """
    h, w, s = ids.shape
    if out is not None:
        ids = np.ascontiguousarray(ids, np.int32)
        prim, zout, bout = out
        if not (prim.shape == ids.shape and zout.shape == ids.shape
                and bout.shape == ids.shape + (2,) and prim.dtype == np.int32
                and zout.dtype == np.float32 and bout.dtype == np.float32
                and all(a.flags.c_contiguous for a in out)):
            raise ValueError("fragments_from_ids: out must be C-contiguous (H, W, S) int32, "
                             "(H, W, S) float32 and (H, W, S, 2) float32 arrays")
    elif reuse_ids and ids.dtype == np.int32 and ids.flags.c_contiguous and ids.flags.writeable:
        prim = ids
    else:
        ids = np.ascontiguousarray(ids, np.int32)
        prim = np.empty((h, w, s), np.int32)
    if out is None:
        zout = np.empty((h, w, s), np.float32)
        bout = np.empty((h, w, s, 2), np.float32)
    m = len(tris)
    if m and m * _NSETUP <= 2 * ids.size:
        # set-up rows at most about the size of the outputs (19 float64 per triangle): the
        # per-triangle set-up once, and one contiguous row per sample's triangle
        rows = np.empty((m, _NSETUP), np.float64)
        _setup_rows(tris.xy, tris.invw, tris.depth, tris.bary, rows)
        _resolve_rows(ids, rows, tris.face, tris.offsets, prim, zout, bout)
    elif m:
        # many triangles per sample (the 1M sphere): set-up rows would cost more than the
        # per-sample set-up they save
        _resolve_ids(ids, tris.face, tris.xy, tris.invw,
                     tris.depth, tris.bary, tris.offsets, prim, zout, bout)
    else:
        prim.fill(-1)
        zout.fill(np.inf)
        bout.fill(0)
    all_stats = dict(tris.stats)
    all_stats.update(stats or {})
    return FragmentBuffer(prim=prim, depth=zout, bary=bout, offsets=tris.offsets,
                          stats=all_stats, lists=lists)


def _warm_kernels() -> None:
    """Compile both set-ups of :func:`fragments_from_ids` (for ``renderlab._warmup``: which
    one a render takes depends on its triangles per sample)."""
    xy = np.array([[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]]])
    one = np.ones((1, 3))
    tris = TriangleList(face=np.zeros(1, np.int32), xy=xy, z=one * 0.5, invw=one.copy(),
                        depth=one * 2.0, bary=np.eye(3)[None].copy(), width=4, height=4,
                        offsets=np.full((1, 2), 0.5), stats={})
    fragments_from_ids(tris, np.zeros((1, 1, 1), np.int32))     # per-sample set-up
    fragments_from_ids(tris, np.zeros((4, 4, 1), np.int32))     # set-up rows


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
