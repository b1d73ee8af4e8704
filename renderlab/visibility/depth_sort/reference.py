"""The depth-sorting method as the course states it (section 5.1.5), in plain Python: the
readable version beside the compiled :mod:`.kernel`, with the same ids sample for sample
(the tests compare them). Slow: small images. The steps, in the chapter's words:

1. **"The surfaces are sorted in order of decreasing depth"**: by greatest depth (NDC z of
   the farthest corner; equal depths keep the order the surfaces were listed in).
2. **"Surface S with the greatest depth is then compared to other surfaces in the list to
   determine whether there are any overlaps in depth. If no depth overlaps occur, S can be
   scan converted."** Where an ``S'`` overlaps ``S`` in depth, ``S`` may still be painted
   first if one of these holds, tried in order (:func:`test_passed`): 1. no depth overlap;
   2. the bounding rectangles in the xy plane do not overlap (x, then y); 3. ``S`` is
   completely behind the overlapping surface relative to the viewing position; 4. the
   overlapping surface is completely in front of ``S`` relative to the viewing position;
   5. the projections of the two surfaces onto the view plane do not overlap.
3. **"Additional comparisons to determine whether any of the surfaces should be
   reordered"**: when every test fails, ``S'`` is moved to the front of the list (the
   *swap*). A surface moved a second time shows a cycle: one of the pair is *split* (by
   the plane of the other, or by the line of one of its edges), the pieces go in front.
4. **"The surfaces are scan-converted in order, starting with the surface of greatest
   depth"**: each writes its position into the samples it covers (the raster core's inside
   test, :func:`renderlab.raster.core.covers`), nearer surfaces painting over farther ones.

Overlapping surfaces in one plane ("different polygons may have same depth") have no
painter's order: they form a *tie group*; where two members cover a sample the depth
buffer's rule decides (nearer, else the first listed). The tolerances are the kernel's.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.core import covers, depth_at, nearer, table_of
from renderlab.raster.setup import canonical_area2, triangle_sample_box
from renderlab.raster.triangles import TriangleList, fragments_from_ids, triangle_list
from renderlab.tolerances import TOL

__all__ = ["depth_sort", "test_passed", "Surface"]

TIE = 7    # two surfaces in one plane that overlap: a tie group (neither is behind)


class Surface:
    """A triangle of the list: ``v`` (3, 8) float64, per corner x, y, NDC z, 1/w, view
    depth and barycentrics in its face; its depth extent, depth gradient and ``box``, the
    pixel rows and columns (i0, i1, j0, j1) its samples may lie in. ``rows`` lists every
    surface made (``row`` is the index there)."""

    def __init__(self, v, face, src, screen, rows):
        self.v, self.face, self.src, self.row = v, int(face), int(src), len(rows)
        self.moved = self.tied = False
        rows.append(self)
        (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = v[:, :3].tolist()
        self.zmin, self.zmax = min(z0, min(z1, z2)), max(z0, max(z1, z2))
        area = canonical_area2(x0, y0, x1, y1, x2, y2)
        self.gx = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / area if area else 0.0
        self.gy = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / area if area else 0.0
        self.box = triangle_sample_box(x0, y0, x1, y1, x2, y2, *screen)
        self.on_screen = self.box[0] <= self.box[1] and self.box[2] <= self.box[3]

    def behind(self, s):
        """How far each corner of ``s`` lies behind this surface's plane (in z), and the
        tolerances: two lists of 3."""
        out = []
        for x, y, z in s.v[:, :3].tolist():
            a, b, z0 = self.gx * (x - self.v[0, 0]), self.gy * (y - self.v[0, 1]), self.v[0, 2]
            out.append((z - (z0 + a + b),
                        TOL.plane_side * (1.0 + abs(z0) + abs(a) + abs(b) + abs(z))))
        return tuple(zip(*out))

    def edge_line(self, e, s):
        """Each corner of ``s`` against the line of edge ``e`` in the view plane, and the
        tolerances (as :meth:`behind`)."""
        (ax, ay), (bx, by) = self.v[e, :2].tolist(), self.v[(e + 1) % 3, :2].tolist()
        dx, dy = bx - ax, by - ay
        return ([dx * (y - ay) - dy * (x - ax) for x, y in s.v[:, :2].tolist()],
                [TOL.split_line * (abs(dx) + abs(dy))] * 3)


def _outside(a, b):
    """An edge line of ``a`` with all of ``b`` on its outer side (or on it)."""
    for e in range(3):
        (s, tol), inner = a.edge_line(e, b), a.edge_line(e, a)[0][(e + 2) % 3]
        if inner != 0.0 and all(v <= tol[0] if inner > 0.0 else v >= -tol[0] for v in s):
            return True
    return False


def test_passed(S, T):
    """The first test that lets ``S`` be painted before ``T``: 1 depth, 2 x, 3 y, 4 behind,
    5 in front, 6 projections (``kernel.TEST_NAMES``); 0 none; ``TIE``. Of two surfaces
    in one plane the first listed face is painted last (the depth buffer keeps it)."""
    if T.zmax < S.zmin or (T.zmax == S.zmin and T.zmin < S.zmax):
        return 1                                      # no overlap in depth
    (i0, i1, j0, j1), (k0, k1, l0, l1) = S.box, T.box
    if j1 < l0 or l1 < j0:
        return 2                                      # bounding rectangles, in x
    if i1 < k0 or k1 < i0:
        return 3                                      # bounding rectangles, in y
    later = S.face >= T.face
    d, eps = T.behind(S)
    if all(v >= -e for v, e in zip(d, eps)):          # S completely behind T's plane
        if not all(v <= e for v, e in zip(d, eps)):
            return 4
        if later:
            d, eps = S.behind(T)
            flat = all(abs(v) <= e for v, e in zip(d, eps))
            return TIE if flat and not (_outside(S, T) or _outside(T, S)) else 4
    d, eps = S.behind(T)
    if all(v <= e for v, e in zip(d, eps)) and (later or any(v < -e for v, e in zip(d, eps))):
        return 5                                      # T completely in front of S's plane
    return 6 if _outside(S, T) or _outside(T, S) else 0   # the projections do not overlap


def _cut(s, values, screen, rows):
    """The pieces of ``s`` on either side of where ``values`` (at its corners) is 0."""
    d, eps = values
    sign = [1 if v > e else -1 if v < -e else 0 for v, e in zip(d, eps)]
    if 1 not in sign or -1 not in sign:
        return []
    sides = ([], [])
    for i, j in ((0, 1), (1, 2), (2, 0)):
        for side, keep in zip(sides, (sign[i] >= 0, sign[i] <= 0)):
            if keep:
                side.append(s.v[i])
        if sign[i] * sign[j] < 0:                     # the edge crosses: its zero point
            t, va, vb = d[i] / (d[i] - d[j]), s.v[i], s.v[j]
            p = np.empty(8)
            p[:4] = va[:4] + t * (vb[:4] - va[:4])    # screen-affine: x, y, z, 1/w
            p[4:] = va[4:] + t * vb[3] / p[3] * (vb[4:] - va[4:])  # perspective-correct
            sides[0].append(p)
            sides[1].append(p)
    return [Surface(np.array([c[0], c[k], c[k + 1]]), s.face, s.src, screen, rows)
            for c in sides for k in range(1, len(c) - 1)]


def split(S, T, screen, rows):
    """Split ``T`` by the plane of ``S``, else ``S`` by the plane of ``T``, else one by the
    line of an edge of the other: (pieces, the one cut, "plane" or "edge")."""
    for target, values, cut in ([(T, S.behind(T), "plane"), (S, T.behind(S), "plane")]
                                + [(S, T.edge_line(e, S), "edge") for e in range(3)]
                                + [(T, S.edge_line(e, T), "edge") for e in range(3)]):
        pieces = _cut(target, values, screen, rows)
        if pieces:
            return pieces, target, cut
    return [], None, None


def paint_order(surfaces, split_cycles, max_splits, screen, rows, ties, events):
    """Steps 2 and 3: the order to paint the sorted ``surfaces`` in, back to front."""
    rest, moved, order, n_splits = list(surfaces), [], [], 0
    while rest or moved:
        S = moved[-1] if moved else rest[0]
        blocker = None
        for T in moved[:-1] + [T for T in rest if T is not S]:
            passed = test_passed(S, T)
            if passed == TIE:
                ties.append((S.row, T.row))
                S.tied = T.tied = True
            if passed == 0:
                blocker = T
                break
        if blocker is not None and not blocker.moved:     # the swap: S' to the front
            events.append((len(order), 0, 0, S.row, blocker.row, -1, -1, 0))
            blocker.moved = True
            (moved if blocker in moved else rest).remove(blocker)
            moved.append(blocker)
            continue
        if blocker is not None and split_cycles and n_splits < max_splits:
            # a cycle: split the pair, else a later link of the chain of moved surfaces
            chain = moved[moved.index(blocker):]
            for a, b in [(S, blocker)] + list(zip(chain, chain[1:])):
                pieces, target, cut = split(a, b, screen, rows)
                if pieces:
                    break
            if pieces:
                n_splits += 1
                events.append((len(order), 1, 1 + (cut == "edge"), a.row, b.row, target.row,
                               pieces[0].row, len(pieces)))
                ties += [(target.row, p.row) for p in pieces] if target.tied else []
                for p in pieces:
                    p.tied = target.tied
                (moved if target in moved else rest).remove(target)
                for s in moved:
                    s.moved = False
                moved += [p for p in reversed(pieces) if p.on_screen]
                continue
        order.append(S)                                   # nothing blocks S: paint it
        (moved if moved else rest).remove(S)
    return order


def depth_sort(geometry, camera, front_mask=None, samples=1, split=True, record=None):
    """The method, run as above; see :func:`renderlab.visibility.depth_sort.depth_sort`."""
    from renderlab.visibility.depth_sort.kernel import fill_record

    tris = triangle_list(geometry, camera, front_mask, samples)
    offsets = tris.offsets
    screen = (offsets[:, 0].min(), offsets[:, 0].max(), offsets[:, 1].min(),
              offsets[:, 1].max(), tris.width, tris.height)
    v = np.concatenate([tris.xy, tris.z[..., None], tris.invw[..., None],
                        tris.depth[..., None], tris.bary], axis=2)
    listed = [Surface(v[t], tris.face[t], t, screen, []) for t in range(len(tris))]
    rows, ties, events = [], [], []                                     # step 1: sort
    surfaces = [Surface(s.v, s.face, s.src, screen, rows)
                for s in sorted((s for s in listed if s.on_screen), key=lambda s: -s.zmax)]
    order = paint_order(surfaces, split, 4 * len(tris) + 64, screen, rows, ties, events)
    group = {}                  # tie groups: the surfaces joined by tie pairs, as sets
    for a, b in ties:
        ga, gb = group.setdefault(a, {a}), group.setdefault(b, {b})
        if ga is not gb:
            ga |= gb
            group.update((r, ga) for r in gb)
    painted = _as_list(order, tris)
    E, TL, _, _, _ = table_of(painted)
    SE, STL, sinva, _, sz = table_of(tris)
    ids = np.full((tris.height, tris.width, len(offsets)), -1, np.int32)
    for k, S in enumerate(order):                                       # step 4
        i0, i1, j0, j1 = S.box
        for i, j, s in np.ndindex(i1 - i0 + 1, j1 - j0 + 1, len(offsets)):
            i, j = i + i0, j + j0
            px, py = j + offsets[s, 0], i + offsets[s, 1]
            if not covers.py_func(E, TL, k, px, py)[0]:
                continue
            u = ids[i, j, s]
            if u >= 0 and group.get(order[u].row, 0) is group.get(S.row, 1):
                a, b = S.src, order[u].src               # a tie: the depth buffer decides
                za = depth_at.py_func(sz, sinva, a, *covers.py_func(SE, STL, a, px, py)[1:])
                zb = depth_at.py_func(sz, sinva, b, *covers.py_func(SE, STL, b, px, py)[1:])
                if not nearer.py_func(za, a, zb, b):
                    continue
            ids[i, j, s] = k
    stats = {"method": "depth_sort", "implementation": "reference", "split": bool(split),
             "pieces": len(order), "reorders": sum(e[1] == 0 for e in events),
             "splits": sum(e[1] == 1 for e in events), "tie_groups": len(
                 {id(g) for g in group.values()})}
    if record is not None:
        fill_record(record, _as_list(rows, tris), [s.src for s in rows],
                    [s.row for s in order], events, len(surfaces), ties, tris)
    return fragments_from_ids(painted, ids, stats)


def _as_list(surfaces, tris):
    """``surfaces`` as a TriangleList (for the raster core and the fragments)."""
    v = np.array([s.v for s in surfaces]).reshape(-1, 3, 8)
    return TriangleList(face=np.array([s.face for s in surfaces], np.int32).reshape(-1),
                        xy=v[:, :, :2].copy(), z=v[:, :, 2].copy(), invw=v[:, :, 3].copy(),
                        depth=v[:, :, 4].copy(), bary=v[:, :, 5:].copy(), width=tris.width,
                        height=tris.height, offsets=tris.offsets, stats=tris.stats)
