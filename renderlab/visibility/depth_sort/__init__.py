"""The depth-sorting method, the painter's algorithm (course section 5.1.5).

The course: "the surfaces are sorted in order of decreasing depth", then "scan-converted in
order, starting with the surface of greatest depth"; a surface ``S`` whose depth overlaps
another needs "additional comparisons to determine whether any of the surfaces should be
reordered", and intersecting surfaces defeat a plain sort (they are split).

- :mod:`.reference`: the method as stated, plain Python (slow: small images);
- :mod:`.kernel`: the same order found compiled, with screen tiles and a parallel
  pre-walk (the default);
- :mod:`.explain`: the figure, the painting as an animation.

``render.depth_sort.implementation: reference`` runs the readable one. Both paint with the
depth buffer's own inside test (:mod:`renderlab.raster.core`) and give the same sample ids.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from renderlab.registry import Method, MethodOptions, implementation_note

__all__ = ["depth_sort", "DepthSortOptions", "METHOD"]


class DepthSortOptions(MethodOptions):
    """``render.depth_sort``."""

    split: bool = Field(True, description="split triangles to break cycles (cyclic overlap, "
                                          "interpenetration); false keeps the naive "
                                          "painter's failures")
    implementation: Literal["kernel", "reference"] = Field(
        "kernel", description="kernel: compiled, screen tiles, parallel pre-walk; reference: "
                              "the readable plain Python version of the same method (slow: "
                              "small images)")


def depth_sort(geometry, camera, front_mask=None, samples: int = 1, split: bool = True,
               record: dict | None = None, *, implementation: str = "kernel",
               pattern: str = "grid"):
    """Render visibility with the depth-sorting (painter's) method.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`).

    Parameters
    ----------
    split : bool
        Split triangles to break cycles (cyclic overlap, interpenetration). False: reorder
        only, and paint a detected cycle as it stands (the naive method's failure).
    record : dict or None
        When a dict, filled with how the order came about (for explain figures); None
        records nothing and costs nothing. Keys, with ``n`` triangles (the culled and
        clipped ones that cover a sample, farthest first, then every split piece in the
        order made) of which ``k`` are painted:

        ``pieces`` : (n, 3, 2) float64
            Raster corners of every triangle, the input of ``kernel.paint``:
            ``paint(np.ascontiguousarray(pieces[order[:j]]), offsets, band_h, ids, ties)``
            on ``ids`` full of -1 paints the first ``j`` of them as the method does; at
            ``j = k`` ``ids`` are the method's (positions in ``order``). A later batch
            ``order[j:j2]`` paints over that with ``first=j``.
        ``order`` : (k,) int64
            Rows of ``pieces`` as painted, back to front.
        ``piece_face`` : (n,) int32
            Source face (``Geometry.faces`` row) of each piece.
        ``piece_split`` : (n,) bool
            Made by a split (not a triangle of the clipped input).
        ``offsets`` : (S, 2) float64, ``band_h`` : int
            The other arguments of ``kernel.paint``.
        ``events`` : list of dict
            Every reorder and split, in the order they happened: ``step`` (triangles
            painted before it: it happened before ``order[step]`` was painted), ``kind``
            (``"reorder"`` or ``"split"``), ``test``, ``p``, ``q`` (rows of ``pieces``).
            A reorder: ``p`` is the surface at the front of the list (the course's ``S``)
            and ``q`` a surface ``S'`` that overlaps it in depth for which none of the tests
            ``TEST_NAMES`` passed (``test`` is ``"none"``); ``q`` moves to the front.
            A split: ``q`` was moved before and again may not follow ``p``, a cycle
            (``test`` is ``"cycle"``); it also has ``cut`` (``"plane"``: by the other's
            plane, ``"edge"``: by the line of an edge of the other in the image plane),
            ``target`` (the row split) and ``new`` (the rows of its pieces).
        ``tie_pairs`` : (t, 2) int64
            Pairs of rows of ``pieces`` found coplanar and overlapping (the course's
            test 4 passed only by their lying in one plane), and each piece of a split
            row in such a pair with that row (it takes its place), each once, sorted.
        ``tie_group`` : (n,) int64
            Tie group of each row (the smallest row of the group), -1 for none.
        ``ties`` : dict or None
            The ``ties`` argument of ``kernel.paint`` (None without tie pairs): per painting
            position ``member`` (k,) int64 (-1, or a row of these tables), and per member
            ``group``, ``source`` (the triangle it comes from, in submission order) and
            ``corners`` (nm, 3, 3) float64 (that triangle's raster x, y, NDC z).
    implementation : {"kernel", "reference"}
        The compiled path (:mod:`.kernel`) or the readable one (:mod:`.reference`: the
        same order, events and record; its pieces are numbered from ``n`` sorted on, the
        kernel's from the number of listed triangles, and its stats hold the counts
        only).

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2), with ``stats``: the
        setup counters plus ``method``, ``comparisons`` (pairs compared), ``reorders``,
        ``splits``, ``unresolved`` (cycles painted unsplit), ``pieces`` (triangles painted),
        ``passed_depth`` / ``passed_x`` / ``passed_y`` / ``passed_behind`` /
        ``passed_front`` / ``passed_projection`` (which test settled each comparison),
        ``samples_written``, ``guard_hit``, ``tile`` (side of the screen tiles, pixels),
        ``coplanar_pairs`` (``tie_pairs`` above), ``tie_groups``, ``tie_samples`` (samples
        where two members of a tie group were compared by depth).
    """
    if implementation == "reference":
        from renderlab.visibility.depth_sort import reference

        return reference.depth_sort(geometry, camera, front_mask, samples, split, record,
                                    pattern)
    from renderlab.visibility.depth_sort import kernel

    return kernel.run(geometry, camera, front_mask, samples, split, record, pattern=pattern)


def _splitting(options) -> str:
    """The plan's words on whether cycles are split."""
    if options.split:
        return "overlap tests, reordering, splitting"
    return "split: false (the naive painter's: cycles stay wrong)"


METHOD = Method("depth_sort", "visibility", depth_sort,
                "depth sort (the painter's, Newell-Newell-Sancha): paint far to near, "
                "reorder and split (section 5.1.5)",
                options=DepthSortOptions, produces=frozenset({"record"}),
                needs=frozenset({"sample_pattern"}),
                note=implementation_note("depth_sort", _splitting),
                figures=("depth_sort_animation",),
                explain="renderlab.visibility.depth_sort.explain")
