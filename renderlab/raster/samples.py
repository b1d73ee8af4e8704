"""Sub-pixel sample patterns, shared by every visibility method and the references.

A pixel (row i, column j) spans [j, j+1) x [i, i+1) in raster coordinates, its centre at
(j + 0.5, i + 0.5). Every pixel uses the same offsets (the FragmentBuffer carries one
(S, 2) table), so every visibility method samples the same points and their images can be
compared sample by sample. ``render.sample_pattern`` chooses them:

* ``grid``: ``samples = 1`` samples the centre only; larger counts a regular grid (one
  sample at the centre of each cell). Each sample stands for an equal share of the pixel,
  but an edge parallel to the grid's columns is counted in whole columns (8 x 8: 2/8 where
  the area is 0.297).
* ``stratified``: one point per cell of the same grid, jittered uniformly inside its cell
  from a fixed seed (the same offsets every run and for every method).
* ``halton``: the first ``samples`` points (indices 1..S) of the Halton sequence in bases
  (2, 3): every prefix is well spread in both axes at once.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sample_offsets", "SUPPORTED_SAMPLES", "PATTERNS", "STRATIFIED_SEED"]

#: Sample counts and their grid (columns, rows).
_GRIDS = {1: (1, 1), 4: (2, 2), 8: (4, 2), 16: (4, 4), 32: (8, 4), 64: (8, 8)}
SUPPORTED_SAMPLES = tuple(_GRIDS)
#: ``render.sample_pattern`` values.
PATTERNS = ("grid", "stratified", "halton")
#: The jitter of ``stratified`` is drawn from this seed (one pattern, reproducible).
STRATIFIED_SEED = 20261222


def _radical_inverse(k: int, base: int) -> float:
    """The digits of ``k`` in ``base`` mirrored about the point (van der Corput)."""
    inv, f = 0.0, 1.0 / base
    while k:
        k, d = divmod(k, base)
        inv += d * f
        f /= base
    return inv


def sample_offsets(samples: int, pattern: str = "grid") -> np.ndarray:
    """Offsets of the sub-pixel samples from the pixel's top-left corner.

    Parameters
    ----------
    samples : int
        One of :data:`SUPPORTED_SAMPLES`.
    pattern : {"grid", "stratified", "halton"}
        See the module docstring.

    Returns
    -------
    offsets : (samples, 2) float64
        (dx, dy) in [0, 1); ``grid`` and ``stratified`` row-major over the grid's cells,
        ``halton`` in sequence order.
    """
    if samples not in _GRIDS:
        raise ValueError(f"samples must be one of {list(SUPPORTED_SAMPLES)}, got {samples}")
    if pattern not in PATTERNS:
        raise ValueError(f"sample pattern must be one of {list(PATTERNS)}, got {pattern!r}")
    if pattern == "halton":
        return np.array([[_radical_inverse(k, 2), _radical_inverse(k, 3)]
                         for k in range(1, samples + 1)])
    nx, ny = _GRIDS[samples]
    gx, gy = np.meshgrid(np.arange(nx, dtype=np.float64), np.arange(ny, dtype=np.float64))
    cells = np.stack([gx.ravel(), gy.ravel()], axis=1)
    if pattern == "grid":
        return (cells + 0.5) / np.array([nx, ny])
    # a fresh generator per call: the same S always gets the same points
    jitter = np.random.default_rng(STRATIFIED_SEED + samples).random((samples, 2))
    return (cells + jitter) / np.array([nx, ny])
