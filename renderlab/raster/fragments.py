"""The FragmentBuffer: the one seam between visibility and shading.

Every hidden-surface method ends here, so every shading method works with every
visibility method, and only visible fragments are shaded.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["FragmentBuffer", "empty_fragments"]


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
    layers : object or None
        Method-specific extras (the A-buffer's per-pixel fragment lists); None otherwise.
    """

    prim: np.ndarray
    depth: np.ndarray
    bary: np.ndarray
    offsets: np.ndarray
    stats: dict = field(default_factory=dict)
    layers: object = None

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


def empty_fragments(height: int, width: int, offsets: np.ndarray) -> FragmentBuffer:
    """A buffer that sees nothing: prim -1, depth +inf."""
    s = len(offsets)
    return FragmentBuffer(
        prim=np.full((height, width, s), -1, np.int32),
        depth=np.full((height, width, s), np.inf, np.float32),
        bary=np.zeros((height, width, s, 2), np.float32),
        offsets=np.asarray(offsets, np.float64),
    )
