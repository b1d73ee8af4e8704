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


TOL = Tolerances()
