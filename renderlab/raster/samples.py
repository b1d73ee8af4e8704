"""Sub-pixel sample patterns, shared by every visibility method and the references.

A pixel (row i, column j) spans [j, j+1) x [i, i+1) in raster coordinates, its centre at
(j + 0.5, i + 0.5). ``samples = 1`` samples the centre only; larger counts use a stratified
grid (one sample at the centre of each cell), so each sample stands for an equal share of
the pixel's area and box-filtered averages equal area coverage.
"""

from __future__ import annotations

import numpy as np

#: Sample counts and their grid (columns, rows).
_GRIDS = {1: (1, 1), 4: (2, 2), 8: (4, 2), 16: (4, 4), 32: (8, 4), 64: (8, 8)}
SUPPORTED_SAMPLES = tuple(_GRIDS)


def sample_offsets(samples: int) -> np.ndarray:
    """Offsets of the sub-pixel samples from the pixel's top-left corner.

    Parameters
    ----------
    samples : int
        One of :data:`SUPPORTED_SAMPLES`.

    Returns
    -------
    offsets : (samples, 2) float64
        (dx, dy) in [0, 1), row-major over the stratified grid.
    """
    if samples not in _GRIDS:
        raise ValueError(f"samples must be one of {list(SUPPORTED_SAMPLES)}, got {samples}")
    nx, ny = _GRIDS[samples]
    xs = (np.arange(nx) + 0.5) / nx
    ys = (np.arange(ny) + 0.5) / ny
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)
