"""Face normals, degenerate faces, vertex merging, smooth vertex normals, closedness.

Whole-mesh passes are numba kernels (``@njit(cache=True)``) or vectorized numpy, no
per-face Python, and never produce NaN: zero-area faces get zero normals (and are
detected, so callers drop them), cancelling vertex-normal sums fall back to the largest
incident face's normal. Tolerances come from :data:`renderlab.tolerances.TOL`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from renderlab.tolerances import TOL

__all__ = ["face_geometry", "face_cross", "face_normals", "degenerate_faces", "merge_vertices",
           "vertex_normals", "is_closed", "signed_volume", "polygon_normals_centroids",
           "split_by_polygon"]

#: Sweep direction for :func:`merge_vertices`: generic (irrational ratios), so that grid-
#: aligned vertices (a plane, a cube, a voxel mesh) do not share projections.
_SWEEP = np.array([1.0, 2.0 ** 0.5, 3.0 ** 0.5]) / 6.0 ** 0.5


@njit(cache=True)
def _face_kernel(v, f, rel_tol):
    m = f.shape[0]
    cross = np.empty((m, 3))
    area2 = np.empty(m)
    degenerate = np.empty(m, np.bool_)
    for i in range(m):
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
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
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


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected components of n nodes joined by edges (a, b): root (smallest id) of each."""
    label = np.arange(n)
    while True:
        la, lb = label[a], label[b]
        diff = la != lb
        if not diff.any():
            return label
        la, lb = la[diff], lb[diff]
        low = np.minimum(la, lb)
        np.minimum.at(label, la, low)        # hook each root onto the smaller root
        np.minimum.at(label, lb, low)
        while True:                          # pointer jumping: every node to its root
            nxt = label[label]
            if np.array_equal(nxt, label):
                break
            label = nxt


def merge_vertices(vertices: np.ndarray, rel_tol: float = TOL.merge_vertices):
    """Group coincident vertices (within ``rel_tol`` times the bounding-box diagonal).

    Vertices at most ``eps = rel_tol * diagonal`` apart are joined, transitively (so the
    groups are the connected components of "closer than eps"). Found by a sort along one
    generic direction and a sweep over neighbours within ``eps`` of it, after collapsing
    exact duplicates: O(n log n), vectorized.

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
    v = np.asarray(vertices, dtype=np.float64)
    n = len(v)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    lo, hi = v.min(0), v.max(0)
    eps = rel_tol * float(np.linalg.norm(hi - lo))
    # Project about the box centre, so that t rounds by ulp(diagonal), not ulp(|v|).
    c = 0.5 * (lo + hi)
    t = (v[:, 0] - c[0]) * _SWEEP[0] + (v[:, 1] - c[1]) * _SWEEP[1] + (v[:, 2] - c[2]) * _SWEEP[2]
    order = np.argsort(t, kind="stable")
    ts, ps = t[order], v[order]
    # Exact duplicates are adjacent in the sorted order (same t; ties keep index order):
    # collapse each run to its first member before the sweep.
    same = np.all(ps[1:] == ps[:-1], axis=1)
    run = np.concatenate([[0], np.cumsum(~same)])           # run id per sorted vertex
    heads = np.flatnonzero(np.concatenate([[True], ~same]))
    th, ph = ts[heads], ps[heads]
    u = len(heads)
    pa, pb = [], []
    active = np.arange(u - 1)
    k = 1
    while active.size:                                       # partners k places further on
        partner = active + k
        keep = partner < u
        active, partner = active[keep], partner[keep]
        keep = th[partner] - th[active] <= eps
        active, partner = active[keep], partner[keep]
        if not active.size:
            break
        close = ((ph[partner] - ph[active]) ** 2).sum(1) <= eps * eps
        pa.append(active[close])
        pb.append(partner[close])
        k += 1
    n_pairs = sum(len(x) for x in pa)
    if u == n and n_pairs == 0:                              # nothing coincides
        return np.arange(n, dtype=np.int64), np.arange(n, dtype=np.int64)
    if n_pairs:
        root = _components(u, np.concatenate(pa), np.concatenate(pb))
    else:
        root = np.arange(u)
    group_sorted = root[run]                                 # per sorted vertex, arbitrary ids
    group = np.empty(n, np.int64)
    group[order] = group_sorted
    first = np.full(n, n, np.int64)
    np.minimum.at(first, group, np.arange(n))                # lowest vertex of each group
    reps = np.flatnonzero(first < n)
    representative = np.sort(first[reps])
    rank = np.empty(n, np.int64)
    rank[group[representative]] = np.arange(len(representative))
    return rank[group], representative


@njit(cache=True)
def _vertex_normal_kernel(v, f, cross, area2, by_angle, n):
    acc = np.zeros((n, 3))
    total = np.zeros(n)
    best = np.full(n, -1, np.int64)          # largest incident face (first on ties)
    for i in range(f.shape[0]):
        s = area2[i]
        if s <= 0.0:
            continue
        nx, ny, nz = cross[i, 0] / s, cross[i, 1] / s, cross[i, 2] / s
        for k in range(3):
            p, q, r = f[i, k], f[i, (k + 1) % 3], f[i, (k + 2) % 3]
            if by_angle:
                dot = ((v[q, 0] - v[p, 0]) * (v[r, 0] - v[p, 0])
                       + (v[q, 1] - v[p, 1]) * (v[r, 1] - v[p, 1])
                       + (v[q, 2] - v[p, 2]) * (v[r, 2] - v[p, 2]))
                w = math.atan2(s, dot)       # corner angle: |e1 x e2| = s at every corner
            else:
                w = s
            acc[p, 0] += w * nx
            acc[p, 1] += w * ny
            acc[p, 2] += w * nz
            total[p] += w
            if best[p] < 0 or s > area2[best[p]]:
                best[p] = i
    return acc, total, best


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
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if cross is None or area2 is None:
        cross, area2, _ = face_geometry(v, f)
    acc, total, best = _vertex_normal_kernel(v, f, np.ascontiguousarray(cross),
                                             np.ascontiguousarray(area2),
                                             weighting == "angle", len(v))
    length = np.sqrt((acc ** 2).sum(1))
    ok = length > TOL.cancelling_normals * total
    out = np.zeros_like(acc)
    out[ok] = acc[ok] / length[ok, None]
    cancelled = ~ok & (best >= 0)
    if cancelled.any():
        b = best[cancelled]
        out[cancelled] = cross[b] / area2[b, None]
    return out


@njit(cache=True)
def _closed_kernel(f, n):
    m = f.shape[0]
    start = np.zeros(n + 1, np.int64)
    for i in range(m):
        for k in range(3):
            start[f[i, k] + 1] += 1
    for a in range(n):
        start[a + 1] += start[a]
    fill = start[:-1].copy()
    target = np.empty(3 * m, np.int64)
    for i in range(m):
        for k in range(3):
            a = f[i, k]
            target[fill[a]] = f[i, (k + 1) % 3]
            fill[a] += 1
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
                return False                 # directed edge a->b twice
            lo, hi = start[b], start[b + 1]  # binary search for b->a
            while lo < hi:
                mid = (lo + hi) // 2
                if target[mid] < a:
                    lo = mid + 1
                else:
                    hi = mid
            if lo == start[b + 1] or target[lo] != a:
                return False                 # no face on the other side of a->b
    return True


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
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        return False
    return bool(_closed_kernel(f, int(f.max()) + 1))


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
    q0 = vertices[faces[:, 0]] - vertices.mean(0)
    return float(np.einsum("ij,ij->", q0, cross) / 6.0)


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
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if cross is None or area2 is None:
        cross, area2, _ = face_geometry(v, f)
    fp = np.asarray(face_polygon)
    if n_polygons == len(f) and np.array_equal(fp, np.arange(len(f))):
        # Every polygon is one triangle (icospheres, mesh files): no accumulation needed.
        normals = np.divide(cross, area2[:, None], out=np.zeros_like(cross),
                            where=area2[:, None] > 0)
        return normals, (v[f[:, 0]] + v[f[:, 1]] + v[f[:, 2]]) / 3.0
    return _polygon_kernel(v, f, np.ascontiguousarray(face_polygon, dtype=np.int64),
                           np.ascontiguousarray(cross), np.ascontiguousarray(area2),
                           int(n_polygons), TOL.cancelling_normals)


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
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    fp = np.ascontiguousarray(face_polygon, dtype=np.int64)
    m = len(f)
    if (np.array_equal(fp, np.arange(m)) and (f[:, 0] != f[:, 1]).all()
            and (f[:, 1] != f[:, 2]).all() and (f[:, 2] != f[:, 0]).all()):
        # One triangle per polygon, three distinct corners: every corner is a new vertex.
        return f.ravel().copy(), np.repeat(fp, 3), np.arange(3 * m, dtype=np.int64).reshape(m, 3)
    order = np.argsort(fp, kind="stable")    # polygons contiguous (near-linear if sorted)
    return _split_kernel(f, fp, order, int(n_vertices))
