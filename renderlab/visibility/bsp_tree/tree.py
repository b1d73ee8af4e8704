"""The BSP tree of a scene's world-space triangles, built once per scene.

A node holds one plane, the plane of its *splitter* polygon, and the polygons lying in it
(the splitter and those coplanar with it); its front subtree holds what lies in front of
the plane (the side the face normal points to), its back subtree what lies behind.
A polygon straddling the plane is cut on it into a front piece and a back piece, each
keeping its original face index.

Choices, each with its reason:

* **Splitter**: at every node, up to :data:`CANDIDATES` polygons spread evenly through the
  node's list are tried and the one that would split the fewest polygons wins (then the
  one balancing front and back best, then the first), as Fuchs, Kedem and Naylor suggest;
  the counts are taken on at most :data:`SAMPLE` polygons spread through the list, so
  choosing costs O(1) per node and the build O(polygons x depth). Polygons of no area
  (no plane) are never splitters.
* **Tolerance**: a corner within ``TOL.plane_side`` (the plane-side tolerance the depth
  sort uses too) times the scene's size of a plane is *on* it. Plane distances are
  computed from unit normals relative to a corner of the splitter, so their round-off is
  ~1e-16 of the scene's size, far below the tolerance: faces sharing an edge with the
  plane (every mesh) stay whole. The tolerance is far below any distance a scene means:
  a polygon kept whole because it crosses a plane by less is out of order only where two
  surfaces are that close, where the depth buffer's own depths are a tie.
* **Pieces** are convex polygons (a triangle cut k times has at most 3 + k corners). A new
  corner on an edge is computed once, from the edge in the polygon's own order, and shared
  by both pieces.
* **Which piece a sample sees**: every cut is kept with the piece, as the cut plane's
  signed distances at the three corners of the original face (:func:`cut_corners`,
  :func:`cut_value`). The sample's point on its face is on the front piece when that
  distance, interpolated at the sample, is >= 0, else on the back piece: the pieces of a
  face partition it exactly, sample for sample, whatever the round-off of their corners.

Classifying the polygons of a node against its plane is the build's cost; a polygon whose
bounding ball clears the plane by twice the tolerance is classified from the ball alone
(the answer its corners would give). Convex meshes give a chain, not a balanced tree:
every face of a convex object has all the others behind its plane, so a 20k-triangle
sphere is a tree 20k nodes deep, built in O(n^2) plane tests (about a second compiled;
a million triangles would take hours). That is the method's nature, not the build's.

The tree depends only on the triangles, so :func:`scene_tree` builds it once per scene and
finds it again by their content (:mod:`renderlab.scene.derived`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from renderlab.tolerances import TOL

__all__ = ["BspTree", "CANDIDATES", "SAMPLE", "PLANE_EPS", "build_tree", "scene_tree",
           "face_planes", "side_tolerance", "plane_distance", "cut_point", "eye_in_front",
           "cut_corners", "cut_value"]

#: Splitter candidates tried per node.
CANDIDATES = 5
#: Polygons of a node on which each candidate's splits are counted.
SAMPLE = 32
#: A corner this close to a plane, relative to the scene's size, is on it (see the note).
PLANE_EPS = TOL.plane_side
#: A polygon's position against a plane.
COPLANAR, FRONT, BACK, STRADDLE = 0, 1, 2, 3


# ----------------------------------------------------------------------- shared arithmetic
@njit(cache=True)
def plane_distance(nx, ny, nz, ox, oy, oz, x, y, z):
    """Signed distance of (x, y, z) from the plane through (ox, oy, oz) with unit normal n:
    positive in front (the side n points to)."""
    return nx * (x - ox) + ny * (y - oy) + nz * (z - oz)


@njit(cache=True)
def cut_point(ax, ay, az, bx, by, bz, da, db):
    """Where the edge a -> b crosses the plane, from the corners' distances da, db (of
    opposite signs)."""
    s = da / (da - db)
    return ax + s * (bx - ax), ay + s * (by - ay), az + s * (bz - az)


@njit(cache=True)
def eye_in_front(nx, ny, nz, ox, oy, oz, eye, forward, perspective):
    """Whether the viewer is on the front side of a plane: the eye point for a perspective
    camera; for an orthographic one the viewer at infinity behind the view direction."""
    if perspective:
        return plane_distance(nx, ny, nz, ox, oy, oz, eye[0], eye[1], eye[2]) > 0.0
    return -(nx * forward[0] + ny * forward[1] + nz * forward[2]) > 0.0


@njit(cache=True)
def cut_corners(bary, invw, t, d0, d1, d2):
    """A cut plane's distances (d0, d1, d2 at the original face's corners) carried to the
    corners of listed triangle ``t`` and weighted by their 1/w.

    With ``bary`` (m, 3, 3) the corners' barycentrics in the face and ``invw`` (m, 3), the
    distance at a sample with edge values e0, e1, e2 is :func:`cut_value` divided by a
    positive factor, so its sign is the side of the sample's point on the face.
    """
    y0 = invw[t, 0] * (bary[t, 0, 0] * d0 + bary[t, 0, 1] * d1 + bary[t, 0, 2] * d2)
    y1 = invw[t, 1] * (bary[t, 1, 0] * d0 + bary[t, 1, 1] * d1 + bary[t, 1, 2] * d2)
    y2 = invw[t, 2] * (bary[t, 2, 0] * d0 + bary[t, 2, 1] * d1 + bary[t, 2, 2] * d2)
    return y0, y1, y2


@njit(cache=True)
def cut_value(e0, e1, e2, y0, y1, y2):
    """The cut plane's distance at a sample, up to a positive factor: >= 0 is the front
    piece's side (the raster core's edge values e0, e1, e2; y from :func:`cut_corners`)."""
    return e0 * y0 + e1 * y1 + e2 * y2


def face_planes(vertices, faces):
    """Every face's plane.

    Parameters
    ----------
    vertices : (nv, 3) float
    faces : (nf, 3) int

    Returns
    -------
    normals : (nf, 3) float64
        Unit normals (right-hand rule), zero where the face has no area.
    origins : (nf, 3) float64
        The face's first corner, the point distances are measured from.
    valid : (nf,) bool
        Faces with a plane: doubled area above ``TOL.degenerate_area`` times the squared
        longest edge.
    """
    v = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)].reshape(-1, 3, 3)
    cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = np.sqrt((cross * cross).sum(axis=1))
    edges = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]], axis=1)
    longest = (edges * edges).sum(axis=2).max(axis=1) if len(v) else np.zeros(0)
    valid = np.isfinite(length) & (length > TOL.degenerate_area * longest)
    normals = np.where(valid[:, None], cross / np.where(valid, length, 1.0)[:, None], 0.0)
    return np.ascontiguousarray(normals), np.ascontiguousarray(v[:, 0]), valid


def side_tolerance(vertices) -> float:
    """Distance within which a corner is on a plane: :data:`PLANE_EPS` times the scene's
    size (largest coordinate magnitude plus largest extent, so a scene far from the origin
    gets the tolerance its coordinates' round-off needs)."""
    v = np.asarray(vertices, np.float64)
    if not len(v):
        return 0.0
    return PLANE_EPS * float(np.abs(v).max() + np.ptp(v, axis=0).max())


# ----------------------------------------------------------------------- the compiled build
@dataclass(frozen=True)
class BspTree:
    """A flattened BSP tree.

    Attributes
    ----------
    node_face : (N,) int32
        The splitter face of each node (its plane), -1 for a node of polygons without area.
    node_front, node_back : (N,) int32
        Child nodes, -1 for none.
    node_first, node_count : (N,) int32
        A node's pieces: ``node_pieces[node_first:node_first + node_count]``.
    node_depth : (N,) int32
        Level of each node, 1 at the root.
    node_pieces : (P,) int32
        Piece ids (into the piece arrays), node by node.
    piece_face : (Q,) int32
        Original face of every polygon made (the pieces in the tree, and polygons that
        were split, which are in no node).
    piece_start, piece_count : (Q,) int32
        Its corners: ``points[piece_start:piece_start + piece_count]``.
    points : (K, 3) float64
        World-space corners.
    piece_cut : (Q,) int32
        Its last cut (into the cut arrays), -1 for an uncut face.
    cut_d : (C, 3) float64
        Signed distances of the cut plane at the original face's three corners.
    cut_front : (C,) bool
        Whether the piece lies on the cut's front side (distance >= 0).
    cut_parent : (C,) int32
        The piece's earlier cut, -1 for none.
    normals, origins : (nf, 3) float64
        The face planes (:func:`face_planes`).
    splits : int
        Polygons cut in two.
    depth : int
        Levels of the tree (0 for an empty scene).
    seconds : float
        Time the build took.
    """

    node_face: np.ndarray
    node_front: np.ndarray
    node_back: np.ndarray
    node_first: np.ndarray
    node_count: np.ndarray
    node_depth: np.ndarray
    node_pieces: np.ndarray
    piece_face: np.ndarray
    piece_start: np.ndarray
    piece_count: np.ndarray
    points: np.ndarray
    piece_cut: np.ndarray
    cut_d: np.ndarray
    cut_front: np.ndarray
    cut_parent: np.ndarray
    normals: np.ndarray
    origins: np.ndarray
    splits: int
    depth: int
    seconds: float

    @property
    def n_nodes(self) -> int:
        return len(self.node_face)

    @property
    def n_pieces(self) -> int:
        return len(self.node_pieces)

    def pieces(self):
        """(face, node depth, (k, 3) corners) of every piece in the tree, node by node."""
        out = []
        for node in range(self.n_nodes):
            a = self.node_first[node]
            for p in self.node_pieces[a:a + self.node_count[node]]:
                s = self.piece_start[p]
                out.append((int(self.piece_face[p]), int(self.node_depth[node]),
                            self.points[s:s + self.piece_count[p]]))
        return out


@njit(cache=True)
def _classify(points, start, count, nx, ny, nz, ox, oy, oz, tol, dist):
    """The polygon's position against the plane; its corners' distances into ``dist``."""
    nfront = 0
    nback = 0
    for k in range(count):
        p = start + k
        d = plane_distance(nx, ny, nz, ox, oy, oz, points[p, 0], points[p, 1], points[p, 2])
        dist[k] = d
        nfront += d > tol
        nback += d < -tol
    if nfront and nback:
        return STRADDLE
    if nfront:
        return FRONT
    if nback:
        return BACK
    return COPLANAR


@njit(cache=True)
def _bound(points, start, count, ball, p):
    """Polygon p's bounding ball: its corners' mean and the farthest corner's distance."""
    cx = 0.0
    cy = 0.0
    cz = 0.0
    for k in range(start, start + count):
        cx += points[k, 0]
        cy += points[k, 1]
        cz += points[k, 2]
    cx, cy, cz = cx / count, cy / count, cz / count
    r2 = 0.0
    for k in range(start, start + count):
        dx, dy, dz = points[k, 0] - cx, points[k, 1] - cy, points[k, 2] - cz
        r2 = max(r2, dx * dx + dy * dy + dz * dz)
    ball[p, 0], ball[p, 1], ball[p, 2], ball[p, 3] = cx, cy, cz, np.sqrt(r2)


@njit(cache=True)
def _choose(work, n, piece_face, piece_start, piece_count, points, normals, origins, valid,
            tol, dist):
    """Position in ``work[:n]`` of the splitter (module note), -1 when no polygon has a
    plane."""
    best = -1
    best_splits = n + 1
    best_balance = n + 1
    last = -1
    for k in range(CANDIDATES):
        pos = (k * n) // CANDIDATES
        if pos == last:
            continue
        last = pos
        f = piece_face[work[pos]]
        if not valid[f]:
            continue
        nx, ny, nz = normals[f, 0], normals[f, 1], normals[f, 2]
        ox, oy, oz = origins[f, 0], origins[f, 1], origins[f, 2]
        splits = 0
        front = 0
        back = 0
        for q in range(min(n, SAMPLE)):
            qpos = q if n <= SAMPLE else (q * n) // SAMPLE
            if qpos == pos:
                continue
            p = work[qpos]
            side = _classify(points, piece_start[p], piece_count[p], nx, ny, nz, ox, oy, oz,
                             tol, dist)
            splits += side == STRADDLE
            front += side == FRONT
            back += side == BACK
        balance = abs(front - back)
        if splits < best_splits or (splits == best_splits and balance < best_balance):
            best, best_splits, best_balance = pos, splits, balance
    if best < 0:
        for pos in range(n):
            if valid[piece_face[work[pos]]]:
                return pos
    return best


@njit(cache=True)
def _split_into(points, start, count, dist, tol, keep_front, out, top):
    """Write the front (``keep_front``) or back piece of a straddling polygon at
    ``out[top:]``; returns its number of corners."""
    m = 0
    for i in range(count):
        j = (i + 1) % count
        di, dj = dist[i], dist[j]
        si = 1 if di > tol else (-1 if di < -tol else 0)
        sj = 1 if dj > tol else (-1 if dj < -tol else 0)
        if (si >= 0) if keep_front else (si <= 0):
            for c in range(3):
                out[top + m, c] = points[start + i, c]
            m += 1
        if si * sj < 0:
            a, b = start + i, start + j
            x, y, z = cut_point(points[a, 0], points[a, 1], points[a, 2],
                                points[b, 0], points[b, 1], points[b, 2], di, dj)
            out[top + m, 0], out[top + m, 1], out[top + m, 2] = x, y, z
            m += 1
    return m


@njit(cache=True)
def _build(vertices, faces, normals, origins, valid, tol, points, piece_face, piece_start,
           piece_count, piece_cut, cut_d, cut_front, cut_parent, node_face, node_front,
           node_back, node_first, node_count, node_depth, node_pieces, lists, ball):
    """Build into preallocated arrays. Returns (ok, nodes, pieces made, corners, cuts,
    pieces in nodes, splits, depth); ``ok`` False when an array was too small (the caller
    retries with larger ones)."""
    nf = faces.shape[0]
    cap_pieces, cap_points = piece_face.shape[0], points.shape[0]
    cap_cuts, cap_nodes = cut_d.shape[0], node_face.shape[0]
    npc = 0
    npt = 0
    for f in range(nf):
        piece_face[f] = f
        piece_start[f] = npt
        piece_count[f] = 3
        piece_cut[f] = -1
        for c in range(3):
            for k in range(3):
                points[npt, k] = vertices[faces[f, c], k]
            npt += 1
        lists[f] = f
        _bound(points, piece_start[f], 3, ball, f)
    npc = nf
    ncut = 0
    nnode = 0
    nin = 0
    splits = 0
    deepest = 0
    if nf == 0:
        return True, 0, 0, 0, 0, 0, 0, 0
    # the work stack holds (node, list start, list length); lists[] is a stack of id lists
    # in the same order, so the list of the entry on top always ends the used part
    stack = np.empty((cap_pieces + 1, 3), np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2] = 0, 0, nf
    top = 1
    node_depth[0] = 1
    nnode = 1
    dist = np.empty(8, np.float64)
    work = np.empty(cap_pieces, np.int64)
    front = np.empty(cap_pieces, np.int64)
    back = np.empty(cap_pieces, np.int64)
    sides = np.empty(cap_pieces, np.int8)
    while top > 0:
        top -= 1
        node, a, n = stack[top, 0], stack[top, 1], stack[top, 2]
        for q in range(n):
            work[q] = lists[a + q]
        deepest = max(deepest, node_depth[node])
        best = _choose(work, n, piece_face, piece_start, piece_count, points, normals,
                       origins, valid, tol, dist)
        node_first[node] = nin
        node_front[node] = -1
        node_back[node] = -1
        if best < 0:
            node_face[node] = -1
            for q in range(n):
                node_pieces[nin] = work[q]
                nin += 1
            node_count[node] = n
            continue
        f = piece_face[work[best]]
        node_face[node] = f
        nx, ny, nz = normals[f, 0], normals[f, 1], normals[f, 2]
        ox, oy, oz = origins[f, 0], origins[f, 1], origins[f, 2]
        # every polygon against the plane first: this loop is the build's cost. A polygon
        # whose bounding ball clears the plane by twice the tolerance has every corner
        # beyond the tolerance, whatever the round-off of the corner's own distance
        # (~1e-16 of the scene's size), so the ball answers as the corners would
        for pos in range(n):
            p = work[pos]
            d = plane_distance(nx, ny, nz, ox, oy, oz, ball[p, 0], ball[p, 1], ball[p, 2])
            if d - ball[p, 3] > 2.0 * tol:
                sides[pos] = FRONT
            elif d + ball[p, 3] < -2.0 * tol:
                sides[pos] = BACK
            else:
                sides[pos] = _classify(points, piece_start[p], piece_count[p], nx, ny, nz,
                                       ox, oy, oz, tol, dist)
        sides[best] = COPLANAR
        nfr = 0
        nbk = 0
        for pos in range(n):
            p = work[pos]
            side = sides[pos]
            if side == COPLANAR:
                node_pieces[nin] = p
                nin += 1
            elif side == FRONT:
                front[nfr] = p
                nfr += 1
            elif side == BACK:
                back[nbk] = p
                nbk += 1
            else:
                k = piece_count[p]
                _classify(points, piece_start[p], k, nx, ny, nz, ox, oy, oz, tol, dist)
                if (npc + 2 > cap_pieces or npt + 2 * k + 4 > cap_points
                        or ncut + 2 > cap_cuts):
                    return False, 0, 0, 0, 0, 0, 0, 0
                g = piece_face[p]
                d0 = plane_distance(nx, ny, nz, ox, oy, oz, vertices[faces[g, 0], 0],
                                    vertices[faces[g, 0], 1], vertices[faces[g, 0], 2])
                d1 = plane_distance(nx, ny, nz, ox, oy, oz, vertices[faces[g, 1], 0],
                                    vertices[faces[g, 1], 1], vertices[faces[g, 1], 2])
                d2 = plane_distance(nx, ny, nz, ox, oy, oz, vertices[faces[g, 2], 0],
                                    vertices[faces[g, 2], 1], vertices[faces[g, 2], 2])
                for half in range(2):
                    keep_front = half == 0
                    m = _split_into(points, piece_start[p], k, dist, tol, keep_front, points,
                                    npt)
                    piece_face[npc] = g
                    piece_start[npc] = npt
                    piece_count[npc] = m
                    _bound(points, npt, m, ball, npc)
                    cut_d[ncut, 0], cut_d[ncut, 1], cut_d[ncut, 2] = d0, d1, d2
                    cut_front[ncut] = keep_front
                    cut_parent[ncut] = piece_cut[p]
                    piece_cut[npc] = ncut
                    if keep_front:
                        front[nfr] = npc
                        nfr += 1
                    else:
                        back[nbk] = npc
                        nbk += 1
                    npt += m
                    npc += 1
                    ncut += 1
                splits += 1
                if k + 2 > dist.shape[0]:
                    dist = np.empty(2 * (k + 2), np.float64)
        node_count[node] = nin - node_first[node]
        if a + nfr + nbk > lists.shape[0] or nnode + 2 > cap_nodes:
            return False, 0, 0, 0, 0, 0, 0, 0
        for q in range(nfr):
            lists[a + q] = front[q]
        for q in range(nbk):
            lists[a + nfr + q] = back[q]
        if nfr:
            node_front[node] = nnode
            node_depth[nnode] = node_depth[node] + 1
            stack[top, 0], stack[top, 1], stack[top, 2] = nnode, a, nfr
            top += 1
            nnode += 1
        if nbk:
            node_back[node] = nnode
            node_depth[nnode] = node_depth[node] + 1
            stack[top, 0], stack[top, 1], stack[top, 2] = nnode, a + nfr, nbk
            top += 1
            nnode += 1
    return True, nnode, npc, npt, ncut, nin, splits, deepest


def build_tree(vertices, faces) -> BspTree:
    """Build the BSP tree of a triangle mesh (compiled).

    Parameters
    ----------
    vertices : (nv, 3) float
        World-space positions.
    faces : (nf, 3) int

    Returns
    -------
    BspTree
    """
    t0 = time.perf_counter()
    v = np.ascontiguousarray(vertices, np.float64)
    f = np.ascontiguousarray(faces, np.int64).reshape(-1, 3)
    normals, origins, valid = face_planes(v, f)
    tol = side_tolerance(v)
    nf = len(f)
    grow = 1
    while True:
        cap = (2 * nf + 64) * grow
        arrays = dict(
            points=np.empty((4 * cap, 3)), piece_face=np.empty(cap, np.int32),
            piece_start=np.empty(cap, np.int32), piece_count=np.empty(cap, np.int32),
            piece_cut=np.empty(cap, np.int32), cut_d=np.empty((cap, 3)),
            cut_front=np.empty(cap, np.bool_), cut_parent=np.empty(cap, np.int32),
            node_face=np.empty(cap, np.int32), node_front=np.empty(cap, np.int32),
            node_back=np.empty(cap, np.int32), node_first=np.empty(cap, np.int32),
            node_count=np.empty(cap, np.int32), node_depth=np.empty(cap, np.int32),
            node_pieces=np.empty(cap, np.int32), lists=np.empty(cap, np.int64),
            ball=np.empty((cap, 4)))
        ok, nn, npc, npt, ncut, nin, splits, depth = _build(
            v, f, normals, origins, valid, tol, **arrays)
        if ok:
            break
        grow *= 4
    cut = {"points": npt, "piece_face": npc, "piece_start": npc, "piece_count": npc,
           "piece_cut": npc, "cut_d": ncut, "cut_front": ncut, "cut_parent": ncut,
           "node_face": nn, "node_front": nn, "node_back": nn, "node_first": nn,
           "node_count": nn, "node_depth": nn, "node_pieces": nin}
    kept = {k: arrays[k][:n].copy() for k, n in cut.items()}
    return BspTree(**kept, normals=normals, origins=origins, splits=int(splits),
                   depth=int(depth), seconds=time.perf_counter() - t0)


def scene_tree(geometry) -> BspTree:
    """The BSP tree of ``geometry``'s faces, built the first time these triangles are seen
    (:func:`renderlab.scene.derived.derived`)."""
    from renderlab.scene.derived import derived

    return derived(geometry, "bsp_tree", lambda g: build_tree(g.vertices, g.faces))


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
