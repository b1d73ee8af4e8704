"""Lights and materials as flat arrays: what the shading kernels and the references read."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LightTable", "MaterialTable", "light_table", "material_table", "area_grid",
           "area_sub_lights", "area_corners"]


@dataclass(frozen=True)
class LightTable:
    """The scene's lights in the course's units.

    Attributes
    ----------
    ambient : (3,) float64
        Ia, the sum of all ambient lights.
    point_position : (np, 3) float64
    point_intensity : (np, 3) float64
        IL of each point light.
    point_attenuation : (np, 3) float64
        (a0, a1, a2) of fatt = 1 / (a0 + a1 d + a2 d^2).
    point_normal : (np, 3) float64
        Emitting direction for one-sided cosine emitters (an area light's sub-lights):
        intensity is scaled by max(0, n . (x - p) / |x - p|). Zero for isotropic lights.
    dir_direction : (nd, 3) float64
        Unit direction each parallel source's light travels.
    dir_intensity : (nd, 3) float64
    point_diffuse : (np,) float64
        1 where the point light's diffuse term counts, 0 for the sub-lights of an area
        light with ``sampling: exact`` (its diffuse term comes from ``area_corners``; they
        add only their specular term). Empty means 1 for every point light.
    area_corners : (na, 4, 3) float64
        The rectangles of the ``sampling: exact`` area lights, corners in the order
        :func:`area_corners` gives (counter-clockwise about the emitting side u x v).
    area_radiance : (na, 3) float64
        L of each of those rectangles.
    """

    ambient: np.ndarray
    point_position: np.ndarray
    point_intensity: np.ndarray
    point_attenuation: np.ndarray
    point_normal: np.ndarray
    dir_direction: np.ndarray
    dir_intensity: np.ndarray
    point_diffuse: np.ndarray = field(default_factory=lambda: np.ones(0))
    area_corners: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 3)))
    area_radiance: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def n_point(self) -> int:
        return len(self.point_position)

    @property
    def n_area(self) -> int:
        """Area lights whose diffuse term is the closed form (``sampling: exact``)."""
        return len(self.area_corners)

    @property
    def n_directional(self) -> int:
        return len(self.dir_direction)


@dataclass(frozen=True)
class MaterialTable:
    """Materials by index (``Geometry.face_material``).

    Attributes
    ----------
    ka, kd, ks : (nm, 3) float64
    shininess : (nm,) float64
    opacity : (nm,) float64
    names : tuple of str
    emission : (nm, 3) float64 or None
        What each material sends to the eye itself; None: nothing.
    """

    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray
    opacity: np.ndarray
    names: tuple
    emission: np.ndarray | None = None


def area_grid(u, v, samples: int) -> tuple[int, int]:
    """The sub-light grid (nu, nv) of an area light: nu * nv == samples exactly.

    Among the factor pairs of ``samples`` the one whose cells are closest to square
    (``|u|/nu`` against ``|v|/nv``, compared on a log scale) wins; ties go to more cells
    along u. A square light with a perfect-square N gets sqrt(N) x sqrt(N); a long thin
    (tube) light puts its cells along its length; a prime N is an N x 1 strip.
    """
    n = int(samples)
    if n < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    lu, lv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    best, best_cost = (n, 1), math.inf
    for nu in range(n, 0, -1):  # descending: a tie keeps the larger nu
        if n % nu:
            continue
        nv = n // nu
        cost = abs(math.log((lu / nu) / (lv / nv)))
        if cost < best_cost - 1e-12:
            best, best_cost = (nu, nv), cost
    return best


def area_sub_lights(center, u, v, radiance, samples: int):
    """The course's distributed source as N one-sided point sub-lights.

    The rectangle ``center +- u/2 +- v/2`` (area A = |u x v|) is cut into the
    :func:`area_grid` of N = ``samples`` equal cells; each cell centre holds a point light
    of intensity ``L * A / N`` with inverse-square attenuation and the emitter normal
    n = (u x v) / |u x v|, so the shading kernels scale it by cos(theta_light) =
    max(0, n . (x - p) / |x - p|): the sub-light emits only to the side u x v points to.
    Summed over the cells this is the midpoint rule for
    ``E(x) = integral of L cos(theta_light) cos(theta) / d^2 dA``.

    Returns
    -------
    position : (N, 3) float64
    intensity : (N, 3) float64
    normal : (N, 3) float64
    """
    c, u, v = (np.asarray(a, np.float64) for a in (center, u, v))
    normal = np.cross(u, v)
    area = float(np.linalg.norm(normal))
    nu, nv = area_grid(u, v, samples)
    a = (np.arange(nu) + 0.5) / nu - 0.5
    b = (np.arange(nv) + 0.5) / nv - 0.5
    aa, bb = np.meshgrid(a, b, indexing="ij")
    position = c + aa.reshape(-1, 1) * u + bb.reshape(-1, 1) * v
    n = nu * nv
    intensity = np.tile(np.asarray(radiance, np.float64) * (area / n), (n, 1))
    return position, intensity, np.tile(normal / area, (n, 1))


def area_corners(center, u, v) -> np.ndarray:
    """(4, 3) float64: the corners ``center -+ u/2 -+ v/2`` of an area light, in the order
    c - u/2 - v/2, c + u/2 - v/2, c + u/2 + v/2, c - u/2 + v/2: counter-clockwise seen from
    the side u x v points to (the emitting side)."""
    c, u, v = (np.asarray(a, np.float64) for a in (center, u, v))
    return np.stack([c - 0.5 * u - 0.5 * v, c + 0.5 * u - 0.5 * v, c + 0.5 * u + 0.5 * v,
                     c - 0.5 * u + 0.5 * v])


def light_table(lights) -> LightTable:
    """Flatten validated ``scene.lights``; an area light becomes its N sub-lights
    (:func:`area_sub_lights`), appended to the point lights in scene order, and with
    ``sampling: exact`` also its rectangle (``area_corners``), the sub-lights then marked
    specular-only (``point_diffuse`` 0)."""
    ambient = np.zeros(3)
    pp, pi, pa, pn, dd, di = [], [], [], [], [], []
    pd, ac, ar = [], [], []
    for light in lights:
        if light.type == "ambient":
            ambient += light.intensity
        elif light.type == "point":
            pp.append(light.position)
            pi.append(light.intensity)
            pa.append(light.attenuation)
            pn.append((0.0, 0.0, 0.0))
            pd.append(1.0)
        elif light.type == "directional":
            d = np.asarray(light.direction, np.float64)
            dd.append(d / np.linalg.norm(d))
            di.append(light.intensity)
        elif light.type == "area":
            pos, inten, normal = area_sub_lights(light.center, light.u, light.v,
                                                 light.radiance, light.samples)
            pp.extend(pos)
            pi.extend(inten)
            pa.extend([(0.0, 0.0, 1.0)] * len(pos))
            pn.extend(normal)
            exact = light.sampling == "exact"
            pd.extend([0.0 if exact else 1.0] * len(pos))
            if exact:
                ac.append(area_corners(light.center, light.u, light.v))
                ar.append(light.radiance)
        else:
            raise ValueError(f"light type {light.type!r} cannot be flattened here")

    def arr(rows):
        return np.asarray(rows, np.float64).reshape(-1, 3)

    return LightTable(ambient=ambient, point_position=arr(pp), point_intensity=arr(pi),
                      point_attenuation=arr(pa), point_normal=arr(pn),
                      dir_direction=arr(dd), dir_intensity=arr(di),
                      point_diffuse=np.asarray(pd, np.float64),
                      area_corners=np.asarray(ac, np.float64).reshape(-1, 4, 3),
                      area_radiance=arr(ar))


def material_table(materials: dict, names: tuple) -> MaterialTable:
    """Arrays of ``scene.materials`` in the order of ``names`` (``Geometry.material_names``)."""
    mats = [materials[n] for n in names]
    return MaterialTable(
        ka=np.asarray([m.ambient for m in mats], np.float64).reshape(-1, 3),
        kd=np.asarray([m.kd for m in mats], np.float64).reshape(-1, 3),
        ks=np.asarray([m.ks for m in mats], np.float64).reshape(-1, 3),
        shininess=np.asarray([m.shininess for m in mats], np.float64),
        opacity=np.asarray([m.opacity for m in mats], np.float64),
        names=tuple(names),
        emission=(np.asarray([m.emission for m in mats], np.float64).reshape(-1, 3)
                  if any(max(getattr(m, "emission", (0, 0, 0))) > 0 for m in mats) else None),
    )
