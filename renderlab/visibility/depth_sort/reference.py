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
The surfaces themselves (their depth extent, the side of a plane or of an edge's line a
point is on, the cut into two pieces) are in :mod:`.surfaces`.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.core import covers, depth_at, nearer, table_of
from renderlab.raster.triangles import fragments_from_ids, triangle_list
from renderlab.visibility.depth_sort.surfaces import Surface, as_triangle_list, cut

__all__ = ["depth_sort", "test_passed"]

TIE = 7    # two surfaces in one plane that overlap: a tie group (neither is behind)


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


def split(S, T, screen, rows):
    """Split ``T`` by the plane of ``S``, else ``S`` by the plane of ``T``, else one by the
    line of an edge of the other: (pieces, the one cut, "plane" or "edge")."""
    for target, values, by in ([(T, S.behind(T), "plane"), (S, T.behind(S), "plane")]
                               + [(S, T.edge_line(e, S), "edge") for e in range(3)]
                               + [(T, S.edge_line(e, T), "edge") for e in range(3)]):
        pieces = cut(target, values, screen, rows)
        if pieces:
            return pieces, target, by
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


def depth_sort(geometry, camera, front_mask=None, samples=1, split=True, record=None,
               pattern="grid"):
    """The method, run as above; see :func:`renderlab.visibility.depth_sort.depth_sort`."""
    from renderlab.visibility.depth_sort.kernel import fill_record

    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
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
    painted = as_triangle_list(order, tris)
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
        fill_record(record, as_triangle_list(rows, tris), [s.src for s in rows],
                    [s.row for s in order], events, len(surfaces), ties, tris)
    return fragments_from_ids(painted, ids, stats)
