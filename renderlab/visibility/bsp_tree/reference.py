"""Binary space partitioning (Fuchs, Kedem and Naylor 1980) as it is stated, in plain Python.
The readable version beside the compiled :mod:`.tree` and :mod:`.kernel`: the same tree and
the same ids, sample for sample (the method's tests compare them); slow, so for small scenes
and images (``render.bsp_tree.implementation=reference``).

1. **Build the tree** (:func:`build_tree`, once per scene). Choose a *splitter* polygon
   (:func:`choose_splitter`: the candidate splitting the fewest). Every other polygon lies
   *in front* of its plane, *behind* it, *in* it (coplanar: every corner within the
   tolerance), or straddles it and is *split* on it (:func:`split`) into a front and a back
   piece of the same face. The node keeps the splitter and its coplanar polygons; the front
   and the back polygons build the two subtrees the same way.
2. **Traverse back to front from the eye** (:func:`back_to_front`): at a node with the eye
   in front of its plane, the back subtree, then the node's polygons, then the front
   subtree; with the eye behind it, the reverse. Nothing painted later can be hidden by
   anything painted earlier.
3. **Paint** (:func:`paint`): each piece, in that order, over the samples its face's
   listed triangles cover (the raster core's inside test and top-left rule,
   :mod:`renderlab.raster.core`), on its own part of the face (the side of each of its
   cuts, :func:`~.tree.cut_value`). The last piece painted on a sample is visible there;
   among the coplanar pieces of one node, the nearest by the raster core's depth, first
   listed on ties, as the depth buffer settles their tie.

The arithmetic shared with the compiled version runs here as plain Python (``.py_func``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from renderlab.raster.core import covers, depth_at, nearer
from renderlab.raster.setup import sample_bbox
from renderlab.visibility.bsp_tree.tree import (CANDIDATES, SAMPLE, cut_corners, cut_point,
                                                cut_value, eye_in_front, face_planes,
                                                plane_distance, side_tolerance)

__all__ = ["Piece", "Node", "build_tree", "choose_splitter", "classify", "split",
           "back_to_front", "paint"]

_covers, _depth_at, _nearer, _bbox = (covers.py_func, depth_at.py_func, nearer.py_func,
                                      sample_bbox.py_func)
_distance, _cut_point, _eye_in_front = (plane_distance.py_func, cut_point.py_func,
                                        eye_in_front.py_func)
_cut_corners, _cut_value = cut_corners.py_func, cut_value.py_func


@dataclass
class Piece:
    """A convex polygon of one face: its corners, and the cuts that made it, each as
    (the cut plane's distances at the face's three corners, whether it is the front side)."""

    face: int
    corners: list
    cuts: tuple = ()


@dataclass
class Node:
    """A node of the tree: one plane, what lies in it, and the two half-spaces' subtrees."""

    face: int = -1                              # the splitter, whose plane this is
    pieces: list = field(default_factory=list)  # the splitter and its coplanar polygons
    front: "Node | None" = None
    back: "Node | None" = None
    depth: int = 1


def classify(corners, plane, tol):
    """A polygon against a plane: "front", "back", "coplanar" or "straddles", and the
    corners' signed distances."""
    dist = [_distance(*plane, *c) for c in corners]
    front, back = any(d > tol for d in dist), any(d < -tol for d in dist)
    return ("straddles" if front and back else "front" if front else "back" if back
            else "coplanar"), dist


def split(piece, plane, dist, tol, face_corners):
    """Cut a straddling piece on the plane: (front piece, back piece). A corner within the
    tolerance goes to both; a new corner where an edge crosses the plane is shared."""
    sides, front, back = [1 if d > tol else -1 if d < -tol else 0 for d in dist], [], []
    k = len(piece.corners)
    for i in range(k):
        j = (i + 1) % k
        if sides[i] >= 0:
            front.append(piece.corners[i])
        if sides[i] <= 0:
            back.append(piece.corners[i])
        if sides[i] * sides[j] < 0:
            p = _cut_point(*piece.corners[i], *piece.corners[j], dist[i], dist[j])
            front.append(p)
            back.append(p)
    d = tuple(_distance(*plane, *c) for c in face_corners)
    return (Piece(piece.face, front, piece.cuts + ((d, True),)),
            Piece(piece.face, back, piece.cuts + ((d, False),)))


def choose_splitter(pieces, planes, valid, tol):
    """Index of the splitter: among up to CANDIDATES pieces spread through the list, the one
    splitting the fewest of up to SAMPLE pieces spread through it (then the best balance
    of front and back, then the first); -1 when no piece has a plane."""
    n = len(pieces)
    sample = range(n) if n <= SAMPLE else [(q * n) // SAMPLE for q in range(SAMPLE)]
    best, best_score = -1, None
    for pos in sorted({(k * n) // CANDIDATES for k in range(CANDIDATES)}):
        if not valid[pieces[pos].face]:
            continue
        sides = [classify(pieces[q].corners, planes[pieces[pos].face], tol)[0]
                 for q in sample if q != pos]
        score = (sides.count("straddles"), abs(sides.count("front") - sides.count("back")))
        if best_score is None or score < best_score:
            best, best_score = pos, score
    if best < 0:
        best = next((pos for pos, p in enumerate(pieces) if valid[p.face]), -1)
    return best


def build_tree(vertices, faces):
    """Step 1: the BSP tree of a triangle mesh, and its size (nodes, depth, pieces, splits)."""
    vertices = np.asarray(vertices, np.float64)
    normals, origins, valid = face_planes(vertices, faces)
    planes = [(*n, *o) for n, o in zip(normals.tolist(), origins.tolist())]
    tol = side_tolerance(vertices)
    corners = [[tuple(vertices[v]) for v in face] for face in np.asarray(faces)]
    size = {"nodes": 0, "depth": 0, "pieces": 0, "splits": 0}
    if not corners:
        return None, size
    root = Node(pieces=[Piece(f, c) for f, c in enumerate(corners)])
    waiting = [root]
    while waiting:
        node = waiting.pop()
        polygons, node.pieces, front, back = node.pieces, [], [], []
        size["nodes"], size["depth"] = size["nodes"] + 1, max(size["depth"], node.depth)
        best = choose_splitter(polygons, planes, valid, tol)
        if best < 0:                            # nothing here has a plane (or any area)
            node.pieces = polygons
        else:
            node.face = polygons[best].face
            plane, keep = planes[node.face], {"coplanar": node.pieces, "front": front,
                                              "back": back}
            for pos, piece in enumerate(polygons):
                side, dist = ("coplanar", None) if pos == best else \
                    classify(piece.corners, plane, tol)
                if side == "straddles":
                    a, b = split(piece, plane, dist, tol, corners[piece.face])
                    front.append(a)
                    back.append(b)
                    size["splits"] += 1
                else:
                    keep[side].append(piece)
        size["pieces"] += len(node.pieces)
        node.front, node.back = (Node(pieces=p, depth=node.depth + 1) if p else None
                                 for p in (front, back))
        waiting += [child for child in (node.front, node.back) if child is not None]
    return root, size


def back_to_front(root, normals, origins, camera):
    """Step 2: the nodes in painting order, farthest from the eye first."""
    order, waiting = [], [("open", root)]
    eye, forward = np.asarray(camera.eye, np.float64), np.asarray(camera.forward, np.float64)
    while waiting:
        what, node = waiting.pop()
        if what == "paint":
            order.append(node)
        if what == "paint" or node is None:
            continue
        eye_front = node.face >= 0 and _eye_in_front(*normals[node.face],
                                                     *origins[node.face], eye, forward,
                                                     camera.perspective)
        far, near = (node.back, node.front) if eye_front else (node.front, node.back)
        waiting += [("open", near), ("paint", node), ("open", far)]   # far is popped first
    return order


def paint(order, table, tris, face_start):
    """Step 3: every sample's visible listed triangle (H, W, S) int32, -1 for none; the
    painting step that left it (H, W, S); and (samples painted, coplanar ties settled)."""
    E, TL, inva, z = table
    h, w, n = tris.height, tris.width, len(tris.offsets)
    ox, oy = tris.offsets[:, 0], tris.offsets[:, 1]
    ids = np.full((h, w, n), -1, np.int32)
    painted = np.full((h, w, n), -1, np.int32)
    writes = ties = 0
    for step, node in enumerate(order):
        for piece in node.pieces:
            for t in range(face_start[piece.face], face_start[piece.face + 1]):
                cuts = [(_cut_corners(tris.bary, tris.invw, t, *d), front)
                        for d, front in piece.cuts]
                x, y = tris.xy[t, :, 0], tris.xy[t, :, 1]
                i0, i1, j0, j1 = _bbox(x.min(), x.max(), y.min(), y.max(), ox.min(),
                                       ox.max(), oy.min(), oy.max(), w, h)
                for i in range(i0, i1 + 1):
                    for j in range(j0, j1 + 1):
                        for s in range(n):
                            px, py = j + ox[s], i + oy[s]
                            inside, e0, e1, e2 = _covers(E, TL, t, px, py)
                            if not inside or any((_cut_value(e0, e1, e2, *cy) >= 0.0) != front
                                                 for cy, front in cuts):
                                continue        # not this face, or another piece of it
                            if painted[i, j, s] == step:    # a coplanar piece is there
                                ties += 1
                                u = ids[i, j, s]
                                _, f0, f1, f2 = _covers(E, TL, u, px, py)
                                if not _nearer(_depth_at(z, inva, t, e0, e1, e2), t,
                                               _depth_at(z, inva, u, f0, f1, f2), u):
                                    continue
                            ids[i, j, s], painted[i, j, s] = t, step
                            writes += 1
    return ids, painted, (writes, ties)
