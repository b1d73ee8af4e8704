"""The FragmentBuffer: the one seam between visibility and shading.

Every hidden-surface method ends here, so every shading method works with every
visibility method, and only visible fragments are shaded. A method that keeps every
contributing surface (the A-buffer) adds its per-pixel fragment lists (``lists``), which
the shading stage composites; nothing else about it is special.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from renderlab.raster.fragment_lists import FragmentLists

__all__ = ["FragmentBuffer"]


@dataclass(frozen=True)
class FragmentBuffer:
    """What is visible at each sub-pixel sample.

    Attributes
    ----------
    prim : (H, W, S) int32
        Index of the visible triangle in ``Geometry.faces``; -1 where nothing is visible.
    depth : (H, W, S) float32
        View-space depth (distance along the camera's forward axis) of the visible point;
        +inf where nothing is visible.
    bary : (H, W, S, 2) float32
        Perspective-correct barycentric coordinates (b1, b2) of the visible point in its
        original (unclipped) triangle; b0 = 1 - b1 - b2. Undefined where ``prim`` is -1.
    offsets : (S, 2) float64
        Sub-pixel sample positions from the pixel's top-left corner (see ``raster.samples``).
    stats : dict
        Method counters for the run record (triangles rasterized, depth tests, ...).
    lists : FragmentLists or None
        Per-pixel fragment lists (every surface covering each pixel, with coverage masks)
        from a method that produces them (the A-buffer); None otherwise.
    """

    prim: np.ndarray
    depth: np.ndarray
    bary: np.ndarray
    offsets: np.ndarray
    stats: dict = field(default_factory=dict)
    lists: FragmentLists | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the image."""
        return self.prim.shape[:2]

    @property
    def samples(self) -> int:
        return self.prim.shape[2]

    @property
    def coverage(self) -> np.ndarray:
        """(H, W) float32: fraction of each pixel's samples that see a surface."""
        return (self.prim >= 0).mean(axis=2, dtype=np.float32)

