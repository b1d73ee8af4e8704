"""Every numerical tolerance renderlab uses, in one place, each with the reason for its value."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TOL", "Tolerances"]


@dataclass(frozen=True)
class Tolerances:
    #: A normal shorter than this is treated as zero (degenerate face, cancelling normals):
    #: far below any real mesh's feature size squared, far above float64 round-off.
    zero_normal: float = 1e-12
    #: Triangles whose doubled area (|cross|) is below this fraction of the squared longest
    #: edge are degenerate: their normal is round-off, not geometry.
    degenerate_area: float = 1e-12
    #: Back-face test: |V.N| below this times |V||N| counts as edge-on (the course's
    #: "V.N = 0, on the line of view"); such faces are kept, since they cover no area.
    edge_on: float = 1e-12
    #: Vertices closer than this (relative to the mesh's bounding-box diagonal) are
    #: treated as coincident when merging for smooth normals and closed-mesh checks.
    merge_vertices: float = 1e-9
    #: A vertex-normal (or polygon-normal) sum shorter than this fraction of the total
    #: weight summed into it has cancelled (faces back to back, a bow-tie polygon): its
    #: direction would be round-off amplified ~1e7 times, so the largest incident face's
    #: normal is used instead.
    cancelling_normals: float = 1e-9
    #: Written-out polygons: a vertex off the polygon's plane by more than this fraction of
    #: the polygon's size is non-planar (warned: fan triangulation then bends it). Scene
    #: files type coordinates with ~6 significant digits, so smaller deviations are typing.
    polygon_planarity: float = 1e-6
    #: Written-out polygons: a corner whose turn (e_in x e_out . n) is below minus this
    #: times |e_in||e_out| is reflex, making the polygon non-convex (warned); collinear
    #: corners within it count as convex, for the same typing-precision reason.
    polygon_convexity: float = 1e-6
    #: Guard band G of the homogeneous clipper: triangles are clipped against |x|, |y| <= G w
    #: (besides near and far), never against the viewport itself. Large enough that almost
    #: no triangle needs it (the viewport is |x|, |y| <= w), small enough that raster
    #: coordinates stay below ~G * size, where float64 edge functions keep ~1e-5 pixel^2
    #: absolute precision at 4k images.
    guard_band: float = 256.0


TOL = Tolerances()
