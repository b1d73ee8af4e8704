"""Lambert's formula for the light a diffuse surface receives from a polygon, in numpy.

The chapter's algorithm as a student reads it; :func:`renderlab.shading.illumination.
polygon_irradiance` is the same arithmetic arranged for the kernels, and the tests hold
the two equal.

A Lambertian polygon of radiance L lights a point P with unit normal N with the irradiance
(course units, no pi)

    E(P) = integral over the polygon of L cos(theta_light) cos(theta) / d^2 dA
         = L N . Phi(P),    Phi = 1/2 sum_i theta_i unit(r_i x r_(i+1)),

r_i = q_i - P the corners as seen from P, theta_i the angle between r_i and r_(i+1)
(Lambert, 1760; N.Phi / pi is the polygon's form factor). The formula holds for a polygon
wholly above P's horizon: a rectangle that reaches below the tangent plane
N.(x - P) = 0 is first cut along it (:func:`clip_to_horizon`), so that the part below
counts nothing, as ``max(N.L, 0)`` does for a point light. The light emits from one side
only, the side of its normal u x v: a point on or behind the light's plane receives
nothing.
"""

from __future__ import annotations

import numpy as np

__all__ = ["emitter_normal", "clip_to_horizon", "lambert_phi", "polygon_irradiance",
           "irradiance_at_points"]


def emitter_normal(corners) -> np.ndarray:
    """(3,) float64: the unit normal of the side the rectangle (4, 3) emits to, from its
    corners ordered as :func:`renderlab.scene.lights.area_corners` gives them."""
    q = np.asarray(corners, np.float64)
    n = np.cross(q[1] - q[0], q[3] - q[0])
    return n / np.linalg.norm(n)


def clip_to_horizon(corners, P, N) -> np.ndarray:
    """The part of a polygon on or above the plane through P with normal N.

    One step of Sutherland-Hodgman: walk the edges; keep a corner above the plane, and
    where an edge crosses the plane, the crossing point.

    Parameters
    ----------
    corners : (k, 3) float
    P : (3,) float
    N : (3,) float

    Returns
    -------
    (m, 3) float64
        The clipped polygon's corners in the same winding (m may be 0).
    """
    q = np.asarray(corners, np.float64)
    height = (q - P) @ N        # signed height above the tangent plane (times |N|)
    out = []
    for i in range(len(q)):
        a, b = q[i - 1], q[i]
        ha, hb = height[i - 1], height[i]
        if (ha >= 0.0) != (hb >= 0.0):
            out.append(a + ha / (ha - hb) * (b - a))
        if hb >= 0.0:
            out.append(b)
    return np.array(out).reshape(-1, 3)


def lambert_phi(polygon, P) -> np.ndarray:
    """(3,) float64: Phi = 1/2 sum_i theta_i unit(r_i x r_(i+1)) of a polygon (m, 3) seen
    from P. A degenerate edge (r_i x r_(i+1) = 0) adds nothing."""
    r = np.asarray(polygon, np.float64) - P
    phi = np.zeros(3)
    for i in range(len(r)):
        a, b = r[i], r[(i + 1) % len(r)]
        c = np.cross(a, b)
        s = np.linalg.norm(c)
        if s > 0.0:
            theta = np.arctan2(s, a @ b)
            phi += 0.5 * theta * c / s
    return phi


def polygon_irradiance(corners, P, N) -> float:
    """E(P) / L: the irradiance at P (unit normal N) per unit radiance of a one-sided
    rectangle (4, 3) (:func:`renderlab.scene.lights.area_corners` order: counter-clockwise
    seen from the lit side)."""
    P = np.asarray(P, np.float64)
    N = np.asarray(N, np.float64)
    q = np.asarray(corners, np.float64)
    if (P - q[0]) @ emitter_normal(q) <= 0.0:
        return 0.0      # on or behind the light's plane: it does not emit that way
    polygon = clip_to_horizon(q, P, N)
    if len(polygon) < 3:
        return 0.0      # wholly below the horizon
    # seen from P the corners run counter-clockwise, so each r_i x r_(i+1) points back
    # from the light, below P's horizon: N.Phi is minus the cosine-weighted solid angle
    return max(-float(N @ lambert_phi(polygon, P)), 0.0)


def irradiance_at_points(corners, points, normals) -> np.ndarray:
    """(n,) float64: :func:`polygon_irradiance` at each of ``points`` (n, 3) with unit
    ``normals`` (n, 3)."""
    return np.array([polygon_irradiance(corners, p, n) for p, n in
                     zip(np.asarray(points, np.float64), np.asarray(normals, np.float64))])
