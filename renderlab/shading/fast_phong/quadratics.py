"""Second-order polynomials in (dx, dy), the arithmetic of the readable fast Phong
(:mod:`.reference`).

A quadratic in (dx, dy) is its 6 coefficients of 1, dx, dy, dx^2, dx dy, dy^2 (a vector
quadratic: (6, 3)); dx, dy are measured from the triangle's centroid.
"""

from __future__ import annotations

import numpy as np

__all__ = ["times", "dot", "linear", "at"]


def times(a, b):
    """The product of two quadratics (6,) truncated after the second order."""
    return np.array([a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[0] * b[2] + a[2] * b[0],
                     a[0] * b[3] + a[1] * b[1] + a[3] * b[0],
                     a[0] * b[4] + a[1] * b[2] + a[2] * b[1] + a[4] * b[0],
                     a[0] * b[5] + a[2] * b[2] + a[5] * b[0]])


def dot(a, b):
    """a.b of two vector quadratics (6, 3), truncated: a quadratic (6,)."""
    return sum(times(a[:, i], b[:, i]) for i in range(3))


def linear(c, a=(0.0, 0.0, 0.0), b=(0.0, 0.0, 0.0)):
    """The vector quadratic c + a dx + b dy: (6, 3)."""
    return np.array([c, a, b, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)], np.float64)


def at(q, dx, dy):
    """A quadratic evaluated directly at the samples (dx, dy) (arrays)."""
    return q[0] + dx * (q[1] + dx * q[3]) + dy * (q[2] + dx * q[4] + dy * q[5])
