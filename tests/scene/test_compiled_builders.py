"""The compiled geometry builders give bit for bit the results of plain numpy versions.

The references below are the same algorithms written plainly (vectorized numpy and a
serial vertex-normal kernel): merge_vertices (sort + sweep + components), vertex_normals,
the one-triangle-per-polygon path of polygon_normals_centroids, the gather of
signed_volume, the closedness test, the icosphere subdivision, the UV sphere. Each is
compared with the compiled code on primitives, meshes with exact and near duplicates, degenerate and cancelling faces, on
one thread and on all (``_threads.PARALLEL_MIN`` lowered so small meshes go parallel).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from renderlab import _threads
from renderlab.scene import normals
from renderlab.scene.shapes import cylinder, icosphere, torus, uv_sphere
from renderlab.scene.shapes._mesh import grid_quads, quads_to_triangles
from renderlab.scene.shapes.icosphere import icosahedron
from renderlab.tolerances import TOL

_SWEEP = normals._SWEEP


# --------------------------------------------------------------------------- references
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


def ref_merge_vertices(vertices: np.ndarray, rel_tol: float = TOL.merge_vertices):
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


@njit(cache=False)
def _ref_vertex_normal_kernel(v, f, cross, area2, by_angle, n):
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


def ref_vertex_normals(vertices: np.ndarray, faces: np.ndarray, weighting: str = "angle",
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
        cross, area2, _ = normals.face_geometry(v, f)
    acc, total, best = _ref_vertex_normal_kernel(v, f, np.ascontiguousarray(cross),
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


def _ref_subdivide(v: np.ndarray, f: np.ndarray):
    """One 1-to-4 split; new midpoints projected onto the unit sphere."""
    nv = len(v)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])   # (3m, 2): ab, bc, ca
    lo = np.minimum(e[:, 0], e[:, 1])
    hi = np.maximum(e[:, 0], e[:, 1])
    _keys, first, inverse = np.unique(lo * nv + hi, return_index=True, return_inverse=True)
    ends_lo, ends_hi = lo[first], hi[first]
    mid = v[ends_lo] + v[ends_hi]
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    m = len(f)
    mids = (inverse.reshape(3, m) + nv).T                            # (m, 3): ab, bc, ca
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ab, bc, ca = mids[:, 0], mids[:, 1], mids[:, 2]
    new_f = np.empty((4 * m, 3), dtype=np.int64)
    new_f[0::4] = np.stack([a, ab, ca], axis=1)
    new_f[1::4] = np.stack([b, bc, ab], axis=1)
    new_f[2::4] = np.stack([c, ca, bc], axis=1)
    new_f[3::4] = np.stack([ab, bc, ca], axis=1)
    return np.concatenate([v, mid]), new_f




def ref_triangle_polygons(v, f, cross, area2):
    normals_ = np.divide(cross, area2[:, None], out=np.zeros_like(cross),
                         where=area2[:, None] > 0)
    return normals_, (v[f[:, 0]] + v[f[:, 1]] + v[f[:, 2]]) / 3.0


def ref_signed_volume_terms(vertices, faces):
    return vertices[faces[:, 0]] - vertices.mean(0)


def ref_icosphere(k):
    v, f = icosahedron()
    for _ in range(k):
        v, f = _ref_subdivide(v, f)
    return v, f, np.arange(len(f), dtype=np.int64)


# --------------------------------------------------------------------------- meshes
def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _meshes():
    rng = np.random.default_rng(8)
    yield "icosphere 4", icosphere(4)[:2]
    v, f, _ = uv_sphere(24, 48)
    yield "uv sphere (seam duplicates)", (v * 3.0 + 1e3, f)
    yield "torus", torus(1.0, 0.3, 40, 24)[:2]
    yield "cylinder", cylinder(30, True)[:2]
    # near duplicates within eps and exact duplicates, shuffled
    base = rng.normal(size=(400, 3))
    eps = TOL.merge_vertices * np.linalg.norm(base.max(0) - base.min(0))
    near = base[rng.integers(0, 400, 150)] + rng.uniform(-0.4, 0.4, (150, 3)) * eps
    exact = base[rng.integers(0, 400, 100)]
    v = np.concatenate([base, near, exact])[rng.permutation(650)]
    f = rng.integers(0, 650, (900, 3))
    yield "random soup with duplicates", (v, f)
    # degenerate and cancelling: repeated indices, back-to-back faces
    v = rng.normal(size=(60, 3))
    f = np.concatenate([rng.integers(0, 60, (80, 3)), [[0, 0, 1], [2, 3, 4], [2, 4, 3]]])
    yield "degenerate and back-to-back", (v, f)
    yield "all one point", (np.ones((5, 3)), np.array([[0, 1, 2], [2, 3, 4]]))


MESHES = list(_meshes())


@pytest.fixture(params=[False, True], ids=["one thread", "all threads"])
def parallel(request, monkeypatch):
    monkeypatch.setattr(_threads, "PARALLEL_MIN", 0 if request.param else 10**12)
    return request.param


@pytest.mark.parametrize("name,mesh", MESHES, ids=[m[0] for m in MESHES])
def test_merge_vertices_matches_the_numpy_sweep(name, mesh, parallel):
    v, _ = mesh
    index, rep = normals.merge_vertices(v)
    want_index, want_rep = ref_merge_vertices(v)
    assert _same(index, want_index) and _same(rep, want_rep)


def test_merge_vertices_joins_near_duplicates():
    """The reference is not vacuous here: the soup has groups of more than one vertex."""
    v = MESHES[4][1][0]
    index, rep = normals.merge_vertices(v)
    assert len(rep) < 560 and len(np.unique(index)) == len(rep)


@pytest.mark.parametrize("weighting", ["angle", "area"])
@pytest.mark.parametrize("name,mesh", MESHES, ids=[m[0] for m in MESHES])
def test_vertex_normals_match_the_serial_kernel(name, mesh, weighting, parallel):
    v, f = mesh
    index, rep = normals.merge_vertices(v)
    pos, f = v[rep], index[f]
    cross, area2, _ = normals.face_geometry(pos, f)
    got = normals.vertex_normals(pos, f, weighting, cross, area2)
    assert _same(got, ref_vertex_normals(pos, f, weighting, cross, area2))
    assert _same(normals.vertex_normals(pos, f, weighting), got)


@pytest.mark.parametrize("name,mesh", MESHES, ids=[m[0] for m in MESHES])
def test_triangle_polygons_and_volume_terms_match(name, mesh, parallel):
    v, f = mesh
    cross, area2, _ = normals.face_geometry(v, f)
    n, c = normals.polygon_normals_centroids(v, f, np.arange(len(f)), len(f), cross, area2)
    want_n, want_c = ref_triangle_polygons(v, f, cross, area2)
    assert _same(n, want_n) and _same(c, want_c)
    got = normals._first_corner_offsets(v, np.ascontiguousarray(f, np.int64), v.mean(0))
    assert _same(got, ref_signed_volume_terms(v, f))


@pytest.mark.parametrize("level", range(7))
def test_icosphere_matches_the_unique_based_subdivision(level):
    got, want = icosphere(level), ref_icosphere(level)
    assert all(_same(a, b) for a, b in zip(got, want))


@pytest.mark.parametrize("n", [1, 2, 63, 64, 65, 1000, 70_001])
def test_bounds_equal_numpy_min_max(n, parallel):
    rng = np.random.default_rng(n)
    v = rng.normal(size=(n, 3))
    assert np.array_equal(normals.bounds(v), [v.min(0), v.max(0)])
    v[rng.integers(0, n), rng.integers(0, 3)] = np.nan
    assert np.array_equal(normals.bounds(v), [v.min(0), v.max(0)], equal_nan=True)


def ref_uv_sphere(stacks: int = 16, slices: int = 32):
    """The UV sphere built with vectorized numpy."""
    if stacks < 2 or slices < 3:
        raise ValueError("uv_sphere needs stacks >= 2 and slices >= 3")
    theta = np.pi * np.arange(1, stacks) / stacks               # polar angle of each ring
    phi = 2.0 * np.pi * np.arange(slices + 1) / slices          # longitude, seam repeated
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), np.broadcast_to(ct, (stacks - 1, slices + 1)),
                     -st * np.sin(phi)], axis=-1).reshape(-1, 3)  # (x, y, -z) is ccw about +y
    vertices = np.concatenate([[[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]], ring])
    grid = 2 + np.arange((stacks - 1) * (slices + 1)).reshape(stacks - 1, slices + 1)
    j = np.arange(slices)
    top = np.stack([np.zeros(slices, np.int64), grid[0, j], grid[0, j + 1]], axis=1)
    bottom = np.stack([grid[-1, j], np.ones(slices, np.int64), grid[-1, j + 1]], axis=1)
    band_faces, band_polygon = quads_to_triangles(grid_quads(grid, wrap_columns=False),
                                                  first_polygon=slices)
    faces = np.concatenate([top, band_faces, bottom])
    polygon = np.concatenate([np.arange(slices), band_polygon,
                              slices * (stacks - 1) + np.arange(slices)]).astype(np.int64)
    return vertices, faces, polygon


@pytest.mark.parametrize("stacks,slices", [(2, 3), (3, 4), (7, 5), (16, 32), (72, 140)])
def test_uv_sphere_matches_the_numpy_builder(stacks, slices):
    got, want = uv_sphere(stacks, slices), ref_uv_sphere(stacks, slices)
    assert all(_same(a, b) for a, b in zip(got, want))


@pytest.mark.parametrize("weighting", ["angle", "area"])
def test_vertex_normals_in_small_weight_chunks_match(weighting, monkeypatch):
    """The corner weights go in chunks (bounded scratch memory); chunk edges change nothing."""
    v, f = MESHES[0][1]
    cross, area2, _ = normals.face_geometry(v, f)
    want = ref_vertex_normals(v, f, weighting, cross, area2)
    for chunk in (1, 7, 1000):
        monkeypatch.setattr(normals, "_WEIGHT_CHUNK", chunk)
        assert _same(normals.vertex_normals(v, f, weighting, cross, area2), want)



@njit(cache=False)
def _ref_closed_kernel(f, n):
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


def _closed_cases():
    v, f, _ = uv_sphere(12, 20)
    index, _rep = normals.merge_vertices(v)
    f = index[f]
    yield "closed", f, True
    yield "one face missing", f[1:], False
    yield "a face twice", np.concatenate([f, f[:1]]), False
    yield "one face flipped", np.concatenate([f[1:], f[:1, [0, 2, 1]]]), False
    yield "self-loop", np.concatenate([f, [[0, 0, 1]]]), False
    yield "two faces back to back", np.array([[0, 1, 2], [0, 2, 1]]), True
    yield "a face and a reversed pair elsewhere", np.array([[0, 1, 2], [3, 4, 5], [3, 5, 4]]), False
    yield "icosphere", icosphere(3)[1], True


CLOSED = list(_closed_cases())


@pytest.mark.parametrize("name,faces,expected", CLOSED, ids=[c[0] for c in CLOSED])
def test_is_closed_matches_the_full_search(name, faces, expected):
    f = np.ascontiguousarray(faces, np.int64)
    assert normals.is_closed(f) is expected
    assert bool(_ref_closed_kernel(f, int(f.max()) + 1)) is expected
