"""Face normals, degenerate faces, vertex merging, smooth vertex normals, closedness.

Whole-mesh passes are numba kernels (``@njit(cache=True)``) or vectorized numpy, no
per-face Python, and never produce NaN: zero-area faces get zero normals (and are
detected, so callers drop them), cancelling vertex-normal sums fall back to the largest
incident face's normal, and corners whose vertex normal points against their face get
their own vertex (:func:`split_against_face`). Tolerances come from
:data:`renderlab.tolerances.TOL`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for as _threads
from renderlab.tolerances import TOL

__all__ = ["bounds", "face_geometry", "face_cross", "face_normals", "degenerate_faces",
           "merge_vertices", "merges_only_seam", "vertex_normals", "split_against_face",
           "is_closed", "signed_volume", "volume_surely_positive", "polygon_normals_centroids",
           "split_by_polygon"]

#: Sweep direction for :func:`merge_vertices`: generic (irrational ratios), so that grid-
#: aligned vertices (a plane, a cube, a voxel mesh) do not share projections.
_SWEEP = np.array([1.0, 2.0 ** 0.5, 3.0 ** 0.5]) / 6.0 ** 0.5


def _indices(a) -> np.ndarray:
    """An index array for the kernels: C-contiguous int32 or int64 as given (no copy;
    the kernels are compiled for both), anything else as int64."""
    a = np.asarray(a)
    if a.dtype in (np.int32, np.int64) and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=np.int64)


@njit(cache=True, parallel=True)
def _bounds_kernel(v, out):
    n = v.shape[0]
    nt = min(n, 64)
    part = np.empty((nt, 2, 3))
    for t in prange(nt):                     # contiguous chunks; NaN wins, as in numpy
        lo0 = t * n // nt
        hi0 = (t + 1) * n // nt
        for c in range(3):
            a = v[lo0, c]
            b = a
            for i in range(lo0 + 1, hi0):
                x = v[i, c]
                if x < a or math.isnan(x):
                    a = a if math.isnan(a) else x
                if x > b or math.isnan(x):
                    b = b if math.isnan(b) else x
            part[t, 0, c] = a
            part[t, 1, c] = b
    for c in range(3):
        a = part[0, 0, c]
        b = part[0, 1, c]
        for t in range(1, nt):
            x, y = part[t, 0, c], part[t, 1, c]
            if x < a or math.isnan(x):
                a = a if math.isnan(a) else x
            if y > b or math.isnan(y):
                b = b if math.isnan(b) else y
        out[0, c] = a
        out[1, c] = b


def bounds(vertices: np.ndarray) -> np.ndarray:
    """(2, 3) float64: ``[vertices.min(0), vertices.max(0)]``, bit for bit, in one compiled
    pass (numpy's strided axis-0 reductions are slow on (n, 3) arrays).

    A non-zero, non-NaN bound is the same number whatever the reduction order. Where a
    bound comes out zero or NaN, numpy's own reduction decides (the sign of a zero and the
    payload of a NaN depend on its order).

    Parameters
    ----------
    vertices : (n, 3) float64, n >= 1
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        raise ValueError("bounds of no vertices")
    out = np.empty((2, 3))
    with _threads(len(v)):
        _bounds_kernel(v, out)
    if not (out != 0.0).all():               # a zero or a NaN bound: numpy's choice
        out = np.array([v.min(0), v.max(0)])
    return out


@njit(cache=True, parallel=True)
def _face_kernel(v, f, rel_tol):
    m = f.shape[0]
    cross = np.empty((m, 3))
    area2 = np.empty(m)
    degenerate = np.empty(m, np.bool_)
    for i in prange(m):
        a, b, c = f[i, 0], f[i, 1], f[i, 2]
        ux, uy, uz = v[b, 0] - v[a, 0], v[b, 1] - v[a, 1], v[b, 2] - v[a, 2]
        wx, wy, wz = v[c, 0] - v[a, 0], v[c, 1] - v[a, 1], v[c, 2] - v[a, 2]
        dx, dy, dz = wx - ux, wy - uy, wz - uz
        cx = uy * wz - uz * wy
        cy = uz * wx - ux * wz
        cz = ux * wy - uy * wx
        cross[i, 0], cross[i, 1], cross[i, 2] = cx, cy, cz
        s = math.sqrt(cx * cx + cy * cy + cz * cz)
        area2[i] = s
        longest2 = max(ux * ux + uy * uy + uz * uz, wx * wx + wy * wy + wz * wz,
                       dx * dx + dy * dy + dz * dz)
        degenerate[i] = s <= rel_tol * longest2
    return cross, area2, degenerate


def face_geometry(vertices: np.ndarray, faces: np.ndarray,
                  rel_tol: float = TOL.degenerate_area):
    """Cross products, doubled areas and the degenerate test of every face, in one pass.

    A face is degenerate when ``|cross| <= rel_tol * (longest edge)^2``: repeated vertex
    indices, coincident or collinear vertices. The test is scale-free (a millimetre-sized
    mesh is not degenerate) and catches a face with all three vertices equal (0 <= 0).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int
    rel_tol : float

    Returns
    -------
    cross : (m, 3) float64
        ``(v1 - v0) x (v2 - v0)``: right-hand-rule direction, length twice the area.
    area2 : (m,) float64
        ``|cross|``.
    degenerate : (m,) bool
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = _indices(faces).reshape(-1, 3)
    with _threads(len(f)):
        return _face_kernel(v, f, float(rel_tol))


def face_cross(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) float64: unnormalized face normals ``(v1 - v0) x (v2 - v0)`` (length twice
    the triangle's area, direction by the right-hand rule)."""
    return face_geometry(vertices, faces)[0]


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) float64: unit face normals by the right-hand rule; zero rows where the
    cross product is exactly zero (:func:`degenerate_faces` is the tolerance test)."""
    cross, area2, _ = face_geometry(vertices, faces)
    return np.divide(cross, area2[:, None], out=np.zeros_like(cross), where=area2[:, None] > 0)


def degenerate_faces(vertices: np.ndarray, faces: np.ndarray,
                     rel_tol: float = TOL.degenerate_area) -> np.ndarray:
    """(m,) bool: zero-area faces relative to their size (see :func:`face_geometry`)."""
    return face_geometry(vertices, faces, rel_tol)[2]


@njit(cache=True)
def _find(parent, a):
    """Root of ``a`` in a union-find forest, halving the path on the way."""
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def _merge_kernel(v, t, order, eps):
    """The sweep of :func:`merge_vertices` over vertices sorted by ``t``, in one pass.

    Returns ``(index, representative, k)``: the first ``k`` entries of ``representative``
    are used. Exact duplicates adjacent in the order share one run head; heads within
    ``eps`` along ``t`` and in space are joined (union-find); groups are numbered in the
    order of their lowest vertex, which is their representative.
    """
    n = v.shape[0]
    run = np.empty(n, np.int64)               # run (head) of each sorted position
    head = np.empty(n, np.int64)              # vertex of each head
    u = 0
    for k in range(n):
        o = order[k]
        if k > 0:
            p = order[k - 1]
            if v[o, 0] == v[p, 0] and v[o, 1] == v[p, 1] and v[o, 2] == v[p, 2]:
                run[k] = u - 1
                continue
        head[u] = o
        run[k] = u
        u += 1
    parent = np.arange(u)
    eps2 = eps * eps
    for a in range(u):                        # partners further on within eps along t
        oa = head[a]
        ta = t[oa]
        for b in range(a + 1, u):
            ob = head[b]
            if not t[ob] - ta <= eps:
                break
            dx = v[ob, 0] - v[oa, 0]
            dy = v[ob, 1] - v[oa, 1]
            dz = v[ob, 2] - v[oa, 2]
            if dx * dx + dy * dy + dz * dz <= eps2:
                ra, rb = _find(parent, a), _find(parent, b)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    group_of_head = np.full(u, -1, np.int64)
    index = np.empty(n, np.int64)
    representative = np.empty(n, np.int64)
    for k in range(n):
        run[k] = _find(parent, run[k])
    pos = np.empty(n, np.int64)
    for k in range(n):
        pos[order[k]] = k
    ng = 0
    for i in range(n):                        # groups in the order of their first vertex
        r = run[pos[i]]
        if group_of_head[r] < 0:
            group_of_head[r] = ng
            representative[ng] = i
            ng += 1
        index[i] = group_of_head[r]
    return index, representative, ng


def merge_vertices(vertices: np.ndarray, rel_tol: float = TOL.merge_vertices):
    """Group coincident vertices (within ``rel_tol`` times the bounding-box diagonal).

    Vertices at most ``eps = rel_tol * diagonal`` apart are joined, transitively (so the
    groups are the connected components of "closer than eps"). Found by a sort along one
    generic direction and a sweep over neighbours within ``eps`` of it, after collapsing
    exact duplicates adjacent in that order: O(n log n), one compiled pass after the sort
    (the groups do not depend on how the sort orders ties).

    Parameters
    ----------
    vertices : (n, 3) float64
    rel_tol : float

    Returns
    -------
    index : (n,) int64
        Group of each vertex, ``0 .. k - 1``; groups numbered in order of their first
        vertex, so a mesh without coincident vertices gets ``arange(n)``.
    representative : (k,) int64
        The first (lowest-index) vertex of each group; ``vertices[representative]`` are
        the merged positions.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    n = len(v)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    lo, hi = bounds(v)
    eps = rel_tol * float(np.linalg.norm(hi - lo))
    # Project about the box centre, so that t rounds by ulp(diagonal), not ulp(|v|).
    c = 0.5 * (lo + hi)
    t = (v[:, 0] - c[0]) * _SWEEP[0] + (v[:, 1] - c[1]) * _SWEEP[1] + (v[:, 2] - c[2]) * _SWEEP[2]
    order = np.argsort(t)
    index, representative, k = _merge_kernel(v, t, order, eps)
    return index, representative[:k].copy()


def merges_only_seam(vertices: np.ndarray, seam_vertices: np.ndarray,
                     seam_partner: np.ndarray, min_distance: float,
                     rel_tol: float = TOL.merge_vertices) -> bool:
    """Would :func:`merge_vertices` join each seam vertex to its partner and nothing else?

    For a mesh ``vertices`` whose canonical form also holds ``seam_vertices`` (each after
    its partner ``vertices[seam_partner[q]]``, the others in the same order), True means
    that merging the canonical form gives ``index`` = each vertex's position in
    ``vertices`` (a seam vertex its partner's) and ``vertices`` as the merged positions,
    bit for bit. Decided with the merge's own numbers (its ``eps`` from the canonical
    form's bounds, its sweep coordinate ``t``, its two tests per pair) for the seam pairs,
    and from ``min_distance`` for the rest: no other pair is closer than ``3 eps`` (so no
    pair passes the distance test, and a seam vertex joins no one else). False: not shown.

    Parameters
    ----------
    vertices : (n, 3) float64
    seam_vertices : (k, 3) float64
    seam_partner : (k,) int
    min_distance : float
        A lower bound on the distance between two of ``vertices`` (as stored).
    rel_tol : float

    Returns
    -------
    bool
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    sv = np.ascontiguousarray(seam_vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        return False
    lo, hi = bounds(v)
    if len(sv):                               # min / max are exact: the canonical bounds
        lo = np.minimum(lo, sv.min(0))
        hi = np.maximum(hi, sv.max(0))
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        return False
    eps = rel_tol * float(np.linalg.norm(hi - lo))
    if not min_distance > 3.0 * eps:
        return False
    if len(sv) == 0:
        return True
    c = 0.5 * (lo + hi)
    pv = v[np.asarray(seam_partner, dtype=np.int64)]

    def sweep(x):                             # merge_vertices' t, element by element
        return ((x[:, 0] - c[0]) * _SWEEP[0] + (x[:, 1] - c[1]) * _SWEEP[1]
                + (x[:, 2] - c[2]) * _SWEEP[2])

    d = sv - pv
    close = (np.abs(sweep(sv) - sweep(pv)) <= eps) & (
        d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2] <= eps * eps)
    return bool(close.all())


@njit(cache=True, parallel=True)
def _corner_weight_kernel(v, f, area2, by_angle, weight):
    """The weight of each corner of each face (m, 3): its angle, or the face's area."""
    for i in prange(f.shape[0]):
        s = area2[i]
        if s <= 0.0:
            continue                         # skipped by the scatter
        for k in range(3):
            if by_angle:
                p, q, r = f[i, k], f[i, (k + 1) % 3], f[i, (k + 2) % 3]
                dot = ((v[q, 0] - v[p, 0]) * (v[r, 0] - v[p, 0])
                       + (v[q, 1] - v[p, 1]) * (v[r, 1] - v[p, 1])
                       + (v[q, 2] - v[p, 2]) * (v[r, 2] - v[p, 2]))
                weight[i, k] = math.atan2(s, dot)  # corner angle: |e1 x e2| = s at every corner
            else:
                weight[i, k] = s


@njit(cache=True)
def _vertex_normal_scatter(f, cross, area2, weight, c0, acc, total, best):
    """Add faces ``c0 .. c0 + len(weight) - 1``: weighted unit normals per vertex, in face
    order, and the largest incident face of each vertex (first on ties)."""
    for j in range(weight.shape[0]):
        i = c0 + j
        s = area2[i]
        if s <= 0.0:
            continue
        nx, ny, nz = cross[i, 0] / s, cross[i, 1] / s, cross[i, 2] / s
        for k in range(3):
            p = f[i, k]
            w = weight[j, k]
            acc[p, 0] += w * nx
            acc[p, 1] += w * ny
            acc[p, 2] += w * nz
            total[p] += w
            if best[p] < 0 or s > area2[best[p]]:
                best[p] = i


@njit(cache=True, parallel=True)
def _vertex_normal_finish(cross, area2, acc, total, best, cancel):
    """Normalize the sums in place; where they cancel, the largest incident face's normal
    (zero where no face with area adds to the vertex: its sum is zero)."""
    n = acc.shape[0]
    for p in prange(n):
        ax, ay, az = acc[p, 0], acc[p, 1], acc[p, 2]
        length = math.sqrt(ax * ax + ay * ay + az * az)
        if length > cancel * total[p]:
            acc[p, 0], acc[p, 1], acc[p, 2] = ax / length, ay / length, az / length
        elif best[p] >= 0:
            b = best[p]
            acc[p, 0] = cross[b, 0] / area2[b]
            acc[p, 1] = cross[b, 1] / area2[b]
            acc[p, 2] = cross[b, 2] / area2[b]
        else:
            acc[p, 0], acc[p, 1], acc[p, 2] = 0.0, 0.0, 0.0
    return acc


#: Faces per chunk of corner weights in :func:`vertex_normals` (bounds its scratch memory:
#: 6 MB instead of 24 bytes per face).
_WEIGHT_CHUNK = 1 << 18


def vertex_normals(vertices: np.ndarray, faces: np.ndarray, weighting: str = "angle",
                   cross=None, area2=None) -> np.ndarray:
    """Smooth vertex normals on the given indexing (merge coincident vertices first).

    Each face adds its unit normal to its three vertices, weighted by the corner angle
    (``"angle"``, Thuermer & Wuethrich: independent of how the surface is triangulated) or
    by the face area (``"area"``). Where the sum cancels (shorter than
    ``TOL.cancelling_normals`` times the summed weights: faces back to back) the vertex
    takes the unit normal of its largest incident face instead.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int
        Zero-area faces add nothing.
    weighting : {"angle", "area"}
    cross, area2 : (m, 3) and (m,) float64, optional
        From :func:`face_geometry`, if already computed.

    Returns
    -------
    (n, 3) float64
        Unit normals; zero for vertices no face with area uses.
    """
    if weighting not in ("angle", "area"):
        raise ValueError(f"unknown normal weighting {weighting!r} (angle | area)")
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = _indices(faces).reshape(-1, 3)
    if cross is None or area2 is None:
        cross, area2, _ = face_geometry(v, f)
    cross = np.ascontiguousarray(cross, dtype=np.float64).reshape(-1, 3)
    area2 = np.ascontiguousarray(area2, dtype=np.float64).reshape(-1)
    m, n = len(f), len(v)
    acc = np.zeros((n, 3))
    total = np.zeros(n)
    best = np.full(n, -1, np.int64)
    weight = np.empty((min(m, _WEIGHT_CHUNK), 3))
    for c0 in range(0, m, _WEIGHT_CHUNK):   # the atan2s in parallel, the sums in face order
        c1 = min(m, c0 + _WEIGHT_CHUNK)
        w = weight[: c1 - c0]
        with _threads(c1 - c0):
            _corner_weight_kernel(v, f[c0:c1], area2[c0:c1], weighting == "angle", w)
        _vertex_normal_scatter(f, cross, area2, w, c0, acc, total, best)
    del weight
    with _threads(n):
        return _vertex_normal_finish(cross, area2, acc, total, best,
                                     float(TOL.cancelling_normals))


@njit(cache=True, parallel=True)
def _against_kernel(f, cross, area2, vn, tol, flag):
    """Bit ``k`` of ``flag[i]``: corner ``k`` of face ``i`` has ``vn . n_i < tol``."""
    for i in prange(f.shape[0]):
        s = area2[i]
        b = 0
        if s > 0.0:
            nx, ny, nz = cross[i, 0] / s, cross[i, 1] / s, cross[i, 2] / s
            for k in range(3):
                p = f[i, k]
                if vn[p, 0] * nx + vn[p, 1] * ny + vn[p, 2] * nz < tol:
                    b |= 1 << k
        flag[i] = b


@njit(cache=True)
def _corner_weight(v, f, area2, j, c, by_angle):
    """The weight face ``j`` adds at its corner ``c`` (as in :func:`vertex_normals`)."""
    s = area2[j]
    if not by_angle:
        return s
    p, q, r = f[j, c], f[j, (c + 1) % 3], f[j, (c + 2) % 3]
    dot = ((v[q, 0] - v[p, 0]) * (v[r, 0] - v[p, 0])
           + (v[q, 1] - v[p, 1]) * (v[r, 1] - v[p, 1])
           + (v[q, 2] - v[p, 2]) * (v[r, 2] - v[p, 2]))
    return math.atan2(s, dot)


@njit(cache=True)
def _split_against_kernel(v, f, cross, area2, flag, by_angle, cancel, n_split):
    """New vertices for the flagged corners: see :func:`split_against_face`."""
    n, m = v.shape[0], f.shape[0]
    need = np.zeros(n, np.bool_)
    for i in range(m):
        if flag[i]:
            for k in range(3):
                if (flag[i] >> k) & 1:
                    need[f[i, k]] = True
    start = np.zeros(n + 1, np.int64)        # incident (face, corner) lists, face order
    for i in range(m):
        for k in range(3):
            if need[f[i, k]] and area2[i] > 0.0:
                start[f[i, k] + 1] += 1
    for p in range(n):
        start[p + 1] += start[p]
    fill = start[:-1].copy()
    inc = np.empty((start[n], 2), np.int64)
    for i in range(m):
        for k in range(3):
            p = f[i, k]
            if need[p] and area2[i] > 0.0:
                inc[fill[p], 0] = i
                inc[fill[p], 1] = k
                fill[p] += 1
    first = np.full(n, -1, np.int64)         # per vertex: its new vertices, chained
    chain = np.empty(n_split, np.int64)
    source = np.empty(n_split, np.int64)
    normal = np.empty((n_split, 3))
    out = f.copy()
    k_new = 0
    for i in range(m):
        if not flag[i]:
            continue
        s = area2[i]
        nx, ny, nz = cross[i, 0] / s, cross[i, 1] / s, cross[i, 2] / s
        for k in range(3):
            if not (flag[i] >> k) & 1:
                continue
            p = f[i, k]
            ax = ay = az = 0.0
            total = 0.0
            for e in range(start[p], start[p + 1]):
                j = inc[e, 0]
                t = area2[j]
                mx, my, mz = cross[j, 0] / t, cross[j, 1] / t, cross[j, 2] / t
                if mx * nx + my * ny + mz * nz > 0.0:    # faces on this face's side
                    w = _corner_weight(v, f, area2, j, inc[e, 1], by_angle)
                    ax += w * mx
                    ay += w * my
                    az += w * mz
                    total += w
            length = math.sqrt(ax * ax + ay * ay + az * az)
            if length > cancel * total and length > 0.0:
                ax, ay, az = ax / length, ay / length, az / length
            else:
                ax, ay, az = nx, ny, nz
            q = first[p]                     # an earlier new vertex with this normal?
            while q >= 0 and not (normal[q, 0] == ax and normal[q, 1] == ay
                                  and normal[q, 2] == az):
                q = chain[q]
            if q < 0:
                q = k_new
                source[q] = p
                normal[q, 0], normal[q, 1], normal[q, 2] = ax, ay, az
                chain[q] = first[p]
                first[p] = q
                k_new += 1
            out[i, k] = n + q
    return source[:k_new].copy(), normal[:k_new].copy(), out


def split_against_face(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray,
                       weighting: str = "angle", cross=None, area2=None,
                       tol: float = TOL.normal_against_face):
    """Give face corners whose vertex normal points against their face their own vertex.

    Where faces wound both ways share a vertex (a sheet listed with both windings, a
    bow-tie's fan, an inconsistently wound mesh file) its smooth normal, or the
    largest-face fallback of a cancelling sum, points away from some of those faces; a
    face interpolating it is then lit from the wrong side by the two-sided flip (decided
    by the face normal). A corner whose vertex normal ``N`` has ``N . n_face < tol``
    (``TOL.normal_against_face``) gets a new vertex at the same position whose normal is
    the smooth normal of the faces on its side: the ``weighting``-weighted sum of the unit
    normals of the vertex's faces ``j`` with ``n_j . n_face > 0`` (the face itself
    included), normalized; where that cancels, the face normal. Corners of one vertex
    whose new normals are equal share one new vertex.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int
    normals : (n, 3) float64
        Vertex normals, from :func:`vertex_normals` on the same indexing.
    weighting : {"angle", "area"}
    cross, area2 : (m, 3) and (m,) float64, optional
        From :func:`face_geometry`, if already computed. Faces without area are skipped.
    tol : float

    Returns
    -------
    source : (k,) int64
        Vertex each new vertex copies (new vertex ``n + q`` is ``vertices[source[q]]``).
    new_normals : (k, 3) float64
    faces : (m, 3) int64
        The faces with split corners re-indexed; the input array itself when ``k == 0``.
    split : int
        Corners split (``>= k``).
    """
    if weighting not in ("angle", "area"):
        raise ValueError(f"unknown normal weighting {weighting!r} (angle | area)")
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = _indices(faces).reshape(-1, 3)
    vn = np.ascontiguousarray(normals, dtype=np.float64).reshape(-1, 3)
    if cross is None or area2 is None:
        cross, area2, _ = face_geometry(v, f)
    cross = np.ascontiguousarray(cross, dtype=np.float64).reshape(-1, 3)
    area2 = np.ascontiguousarray(area2, dtype=np.float64).reshape(-1)
    flag = np.empty(len(f), np.uint8)
    with _threads(len(f)):
        _against_kernel(f, cross, area2, vn, float(tol), flag)
    if not flag.any():
        return np.zeros(0, np.int64), np.zeros((0, 3)), faces, 0
    split = int(np.array([0, 1, 1, 2, 1, 2, 2, 3])[flag].sum())     # set bits
    source, new_normals, out = _split_against_kernel(
        v, f, cross, area2, flag, weighting == "angle", float(TOL.cancelling_normals), split)
    return source, new_normals, out, split


@njit(cache=True)
def _closed_kernel(f, n):
    """Closed and consistently oriented, from every vertex's sorted outgoing edges.

    No self-loop, no directed edge twice, and every "upward" edge a -> b (a < b) has its
    reverse: reversal then maps the upward edges one-to-one into the downward ones, so
    equal counts mean every downward edge has its reverse too (half the searches).
    """
    m = f.shape[0]
    start = np.zeros(n + 1, np.int64)
    for i in range(m):
        for k in range(3):
            start[f[i, k] + 1] += 1
    for a in range(n):
        start[a + 1] += start[a]
    fill = start[:-1].copy()
    target = np.empty(3 * m, np.int32)
    for i in range(m):
        for k in range(3):
            a = f[i, k]
            target[fill[a]] = f[i, (k + 1) % 3]
            fill[a] += 1
    up = 0
    down = 0
    for a in range(n):                       # sort each vertex's outgoing edges
        lo, hi = start[a], start[a + 1]
        if hi - lo > 32:
            target[lo:hi] = np.sort(target[lo:hi])
        else:                                # insertion sort: valences are small
            for e in range(lo + 1, hi):
                x = target[e]
                j = e - 1
                while j >= lo and target[j] > x:
                    target[j + 1] = target[j]
                    j -= 1
                target[j + 1] = x
    for a in range(n):
        for e in range(start[a], start[a + 1]):
            b = target[e]
            if b == a or (e > start[a] and target[e - 1] == b):
                return False                 # a self-loop, or directed edge a->b twice
            if b < a:
                down += 1
                continue
            up += 1
            lo, hi = start[b], start[b + 1]  # binary search for b->a
            while lo < hi:
                mid = (lo + hi) // 2
                if target[mid] < a:
                    lo = mid + 1
                else:
                    hi = mid
            if lo == start[b + 1] or target[lo] != a:
                return False                 # no face on the other side of a->b
    return up == down


def is_closed(faces: np.ndarray) -> bool:
    """Closed, consistently oriented: every edge in exactly two faces, opposite directions.

    Equivalently, no directed edge occurs twice, and the set of directed edges equals the
    set of their reverses. Topology only: use merged vertex indices (see
    :func:`merge_vertices`), so split vertices along a seam do not open the mesh.

    Parameters
    ----------
    faces : (m, 3) int

    Returns
    -------
    bool
        False for an empty mesh.
    """
    f = _indices(faces).reshape(-1, 3)
    if len(f) == 0:
        return False
    return bool(_closed_kernel(f, int(f.max()) + 1))


@njit(cache=True, parallel=True)
def _first_corner_offsets(v, f, c):
    """(m, 3): ``v[f[:, 0]] - c``."""
    out = np.empty((f.shape[0], 3))
    for i in prange(f.shape[0]):
        a = f[i, 0]
        for k in range(3):
            out[i, k] = v[a, k] - c[k]
    return out


@njit(cache=True, parallel=True)
def _triangle_polygons(v, f, cross, area2):
    """Normals and centroids when every polygon is one triangle: ``cross / area2`` (zero
    without area) and ``(v0 + v1 + v2) / 3``."""
    m = f.shape[0]
    normals = np.zeros((m, 3))
    centroids = np.empty((m, 3))
    for i in prange(m):
        s = area2[i]
        a, b, c = f[i, 0], f[i, 1], f[i, 2]
        for k in range(3):
            if s > 0.0:
                normals[i, k] = cross[i, k] / s
            centroids[i, k] = (v[a, k] + v[b, k] + v[c, k]) / 3.0
    return normals, centroids


def signed_volume(vertices: np.ndarray, faces: np.ndarray, cross=None) -> float:
    """Enclosed volume by the divergence theorem, ``sum(q0 . (q1 x q2)) / 6``.

    Positive for a closed mesh whose faces are counter-clockwise from outside, negative if
    it is inside out. Computed about the vertex centroid ``c`` (``q = p - c``) to limit
    cancellation, as ``(p0 - c) . ((p1 - p0) x (p2 - p0))``, which is the same number.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int
    cross : (m, 3) float64, optional
        From :func:`face_geometry`, if already computed.

    Returns
    -------
    float
    """
    if len(faces) == 0:
        return 0.0
    if cross is None:
        cross = face_cross(vertices, faces)
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = _indices(faces).reshape(-1, 3)
    with _threads(len(f)):
        q0 = _first_corner_offsets(v, f, v.mean(0))
    return float(np.einsum("ij,ij->", q0, cross) / 6.0)


@njit(cache=True, parallel=True)
def _volume_kernel(v, f, cross, c):
    """``sum(q0 . cross)`` with ``q0 = v[f[:, 0]] - c`` (as :func:`signed_volume`'s
    terms), and the sum of the terms' magnitudes, in 64 chunks added in order."""
    m = f.shape[0]
    nt = max(1, min(m, 64))
    part = np.zeros((nt, 2))
    c0, c1, c2 = c[0], c[1], c[2]
    for t in prange(nt):
        t0 = t1 = t2 = 0.0                   # one sum per coordinate: three chains
        s0 = s1 = s2 = 0.0
        for i in range(t * m // nt, (t + 1) * m // nt):
            a = f[i, 0]
            x = (v[a, 0] - c0) * cross[i, 0]
            y = (v[a, 1] - c1) * cross[i, 1]
            z = (v[a, 2] - c2) * cross[i, 2]
            t0 += x
            t1 += y
            t2 += z
            s0 += abs(x)
            s1 += abs(y)
            s2 += abs(z)
        part[t, 0] = t0 + t1 + t2
        part[t, 1] = s0 + s1 + s2
    total = 0.0
    size = 0.0
    for t in range(nt):
        total += part[t, 0]
        size += part[t, 1]
    return total, size


def volume_surely_positive(vertices: np.ndarray, faces: np.ndarray, cross) -> bool:
    """True when :func:`signed_volume` would return a positive number, decided without
    its (m, 3) temporary: the same terms, summed in another order, are above twice the
    round-off bound ``gamma_n sum |term|`` (n = 3 m + 3 terms, ``gamma_n`` ~ n u) that
    holds for any order of summation, so both sums have the exact sum's sign. False: not
    shown (call :func:`signed_volume`).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int
    cross : (m, 3) float64
        From :func:`face_geometry`.
    """
    if len(faces) == 0:
        return False
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = _indices(faces).reshape(-1, 3)
    cr = np.ascontiguousarray(cross, dtype=np.float64).reshape(-1, 3)
    with _threads(len(f)):
        total, size = _volume_kernel(v, f, cr, v.mean(0))
    gamma = 1.01 * (3 * len(f) + 3) * 2.0 ** -53
    return bool(total > 2.0 * gamma * size * 1.01 and math.isfinite(size))


@njit(cache=True)
def _polygon_kernel(v, f, fp, cross, area2, npoly, cancel):
    m = f.shape[0]
    summed = np.zeros((npoly, 3))
    total = np.zeros(npoly)
    best = np.full(npoly, -1, np.int64)
    for i in range(m):
        p = fp[i]
        summed[p, 0] += cross[i, 0]
        summed[p, 1] += cross[i, 1]
        summed[p, 2] += cross[i, 2]
        total[p] += area2[i]
        if best[p] < 0 or area2[i] > area2[best[p]]:
            best[p] = i
    normal = np.zeros((npoly, 3))
    for p in range(npoly):
        s = math.sqrt(summed[p, 0] ** 2 + summed[p, 1] ** 2 + summed[p, 2] ** 2)
        if s > cancel * total[p]:
            for c in range(3):
                normal[p, c] = summed[p, c] / s
        elif best[p] >= 0 and area2[best[p]] > 0.0:
            for c in range(3):
                normal[p, c] = cross[best[p], c] / area2[best[p]]
    # Centroid weights: area signed along the polygon normal; else unsigned; else 1 each.
    w_signed = np.zeros(npoly)
    w_count = np.zeros(npoly)
    c_signed = np.zeros((npoly, 3))
    c_area = np.zeros((npoly, 3))
    c_mean = np.zeros((npoly, 3))
    for i in range(m):
        p = fp[i]
        sa = cross[i, 0] * normal[p, 0] + cross[i, 1] * normal[p, 1] + cross[i, 2] * normal[p, 2]
        w_signed[p] += sa
        w_count[p] += 1.0
        for c in range(3):
            centre = (v[f[i, 0], c] + v[f[i, 1], c] + v[f[i, 2], c]) / 3.0
            c_signed[p, c] += sa * centre
            c_area[p, c] += area2[i] * centre
            c_mean[p, c] += centre
    centroid = np.zeros((npoly, 3))
    for p in range(npoly):
        for c in range(3):
            if w_signed[p] > 0.0:
                centroid[p, c] = c_signed[p, c] / w_signed[p]
            elif total[p] > 0.0:
                centroid[p, c] = c_area[p, c] / total[p]
            elif w_count[p] > 0.0:
                centroid[p, c] = c_mean[p, c] / w_count[p]
    return normal, centroid


@njit(cache=True)
def _run_starts(fp, npoly):
    """(npoly + 1,) int64 start of each polygon's faces when ``fp`` is non-decreasing and
    within ``0 .. npoly - 1`` (polygon ``p``'s faces are ``start[p] .. start[p + 1] - 1``, in
    face order); a zero-length array otherwise."""
    m = fp.shape[0]
    start = np.zeros(npoly + 1, np.int64)
    prev = 0
    for i in range(m):
        p = fp[i]
        if p < prev or p >= npoly:
            return np.zeros(0, np.int64)
        prev = p
        start[p + 1] += 1
    for p in range(npoly):
        start[p + 1] += start[p]
    return start


@njit(cache=True, parallel=True)
def _polygon_runs_kernel(v, f, cross, area2, start, cancel):
    """:func:`_polygon_kernel` for polygons whose faces are contiguous runs (``start``):
    the same sums in the same (face) order, kept in registers, one polygon per iteration;
    no per-polygon scratch arrays. Bit for bit the same results."""
    npoly = start.shape[0] - 1
    normal = np.zeros((npoly, 3))
    centroid = np.zeros((npoly, 3))
    for p in prange(npoly):
        lo, hi = start[p], start[p + 1]
        if lo == hi:
            continue
        s0 = s1 = s2 = 0.0
        total = 0.0
        best = -1
        for i in range(lo, hi):
            s0 += cross[i, 0]
            s1 += cross[i, 1]
            s2 += cross[i, 2]
            total += area2[i]
            if best < 0 or area2[i] > area2[best]:
                best = i
        n0 = n1 = n2 = 0.0
        s = math.sqrt(s0 ** 2 + s1 ** 2 + s2 ** 2)
        if s > cancel * total:
            n0, n1, n2 = s0 / s, s1 / s, s2 / s
        elif area2[best] > 0.0:
            n0 = cross[best, 0] / area2[best]
            n1 = cross[best, 1] / area2[best]
            n2 = cross[best, 2] / area2[best]
        normal[p, 0], normal[p, 1], normal[p, 2] = n0, n1, n2
        w_signed = 0.0
        w_count = 0.0
        cs0 = cs1 = cs2 = 0.0
        ca0 = ca1 = ca2 = 0.0
        cm0 = cm1 = cm2 = 0.0
        for i in range(lo, hi):
            sa = cross[i, 0] * n0 + cross[i, 1] * n1 + cross[i, 2] * n2
            w_signed += sa
            w_count += 1.0
            a, b, c = f[i, 0], f[i, 1], f[i, 2]
            e0 = (v[a, 0] + v[b, 0] + v[c, 0]) / 3.0
            e1 = (v[a, 1] + v[b, 1] + v[c, 1]) / 3.0
            e2 = (v[a, 2] + v[b, 2] + v[c, 2]) / 3.0
            cs0 += sa * e0
            cs1 += sa * e1
            cs2 += sa * e2
            t = area2[i]
            ca0 += t * e0
            ca1 += t * e1
            ca2 += t * e2
            cm0 += e0
            cm1 += e1
            cm2 += e2
        if w_signed > 0.0:
            centroid[p, 0], centroid[p, 1], centroid[p, 2] = (cs0 / w_signed, cs1 / w_signed,
                                                              cs2 / w_signed)
        elif total > 0.0:
            centroid[p, 0], centroid[p, 1], centroid[p, 2] = ca0 / total, ca1 / total, ca2 / total
        else:
            centroid[p, 0], centroid[p, 1], centroid[p, 2] = (cm0 / w_count, cm1 / w_count,
                                                              cm2 / w_count)
    return normal, centroid


def polygon_normals_centroids(vertices: np.ndarray, faces: np.ndarray,
                              face_polygon: np.ndarray, n_polygons: int,
                              cross=None, area2=None):
    """Unit normal and area-weighted centroid of each source polygon from its triangles.

    The normal is the normalized sum of the triangles' cross products (twice the polygon's
    vector area, Newell's normal for a fan); where that cancels (``TOL.cancelling_normals``),
    the largest triangle's normal. The centroid weights each triangle's centroid by its
    area signed along the polygon normal (exact for a simple polygon's fan, convex or not);
    where the signed areas do not sum to a positive area, by unsigned areas; with no area
    at all, the mean of the triangle centroids.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int
    face_polygon : (m,) int
        Polygon of each face, ``0 .. n_polygons - 1``.
    n_polygons : int
    cross, area2 : (m, 3) and (m,) float64, optional
        From :func:`face_geometry`, if already computed.

    Returns
    -------
    normals : (n_polygons, 3) float64
        Unit, or zero for a polygon without area.
    centroids : (n_polygons, 3) float64
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = _indices(faces).reshape(-1, 3)
    if cross is None or area2 is None:
        cross, area2, _ = face_geometry(v, f)
    fp = np.asarray(face_polygon)
    if n_polygons == len(f) and np.array_equal(fp, np.arange(len(f))):
        # Every polygon is one triangle (icospheres, mesh files): no accumulation needed.
        with _threads(len(f)):
            return _triangle_polygons(v, f, np.ascontiguousarray(cross, dtype=np.float64),
                                      np.ascontiguousarray(area2, dtype=np.float64))
    fp = _indices(face_polygon)
    cross, area2 = np.ascontiguousarray(cross), np.ascontiguousarray(area2)
    start = _run_starts(fp, int(n_polygons))
    if len(start):
        # Each polygon's faces contiguous (primitives' quads and caps): per-polygon sums in
        # registers, in parallel, instead of ~22 scratch numbers per polygon.
        with _threads(len(f)):
            return _polygon_runs_kernel(v, f, cross, area2, start, TOL.cancelling_normals)
    return _polygon_kernel(v, f, fp, cross, area2, int(n_polygons), TOL.cancelling_normals)


@njit(cache=True)
def _split_kernel(f, fp, order, nv):
    m = f.shape[0]
    stamp = np.full(nv, -1, np.int64)
    slot = np.empty(nv, np.int64)
    source = np.empty(3 * m, np.int64)
    owner = np.empty(3 * m, np.int64)
    out = np.empty((m, 3), np.int64)
    k = 0
    for j in range(m):
        i = order[j]
        p = fp[i]
        for c in range(3):
            a = f[i, c]
            if stamp[a] != p:
                stamp[a] = p
                slot[a] = k
                source[k] = a
                owner[k] = p
                k += 1
            out[i, c] = slot[a]
    return source[:k], owner[:k], out


def split_by_polygon(faces: np.ndarray, face_polygon: np.ndarray, n_vertices: int):
    """Give every source polygon its own copies of its vertices (faceted shading).

    Parameters
    ----------
    faces : (m, 3) int
    face_polygon : (m,) int
    n_vertices : int
        Size of the vertex array ``faces`` indexes.

    Returns
    -------
    source : (k,) int64
        Original vertex of each new vertex (one per distinct (polygon, vertex) pair, in
        polygon order).
    polygon : (k,) int64
        Polygon of each new vertex.
    faces : (m, 3) int64
        The faces on the new vertices.
    """
    f = _indices(faces).reshape(-1, 3)
    fp = _indices(face_polygon)
    m = len(f)
    if (np.array_equal(fp, np.arange(m)) and (f[:, 0] != f[:, 1]).all()
            and (f[:, 1] != f[:, 2]).all() and (f[:, 2] != f[:, 0]).all()):
        # One triangle per polygon, three distinct corners: every corner is a new vertex.
        return f.ravel().copy(), np.repeat(fp, 3), np.arange(3 * m, dtype=np.int64).reshape(m, 3)
    order = np.argsort(fp, kind="stable")    # polygons contiguous (near-linear if sorted)
    return _split_kernel(f, fp, order, int(n_vertices))


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
