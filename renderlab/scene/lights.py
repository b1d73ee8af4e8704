"""Lights and materials as flat arrays: what the shading kernels and the references read."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LightTable", "MaterialTable", "light_table", "material_table"]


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
    """

    ambient: np.ndarray
    point_position: np.ndarray
    point_intensity: np.ndarray
    point_attenuation: np.ndarray
    point_normal: np.ndarray
    dir_direction: np.ndarray
    dir_intensity: np.ndarray

    @property
    def n_point(self) -> int:
        return len(self.point_position)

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
    """

    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray
    opacity: np.ndarray
    names: tuple


def light_table(lights) -> LightTable:
    """Flatten validated ``scene.lights``. Area lights are expanded by their own issue."""
    ambient = np.zeros(3)
    pp, pi, pa, pn, dd, di = [], [], [], [], [], []
    for light in lights:
        if light.type == "ambient":
            ambient += light.intensity
        elif light.type == "point":
            pp.append(light.position)
            pi.append(light.intensity)
            pa.append(light.attenuation)
            pn.append((0.0, 0.0, 0.0))
        elif light.type == "directional":
            d = np.asarray(light.direction, np.float64)
            dd.append(d / np.linalg.norm(d))
            di.append(light.intensity)
        else:  # the plan stops area lights before shading until their issue lands
            raise ValueError(f"light type {light.type!r} cannot be flattened here")

    def arr(rows):
        return np.asarray(rows, np.float64).reshape(-1, 3)

    return LightTable(ambient=ambient, point_position=arr(pp), point_intensity=arr(pi),
                      point_attenuation=arr(pa), point_normal=arr(pn),
                      dir_direction=arr(dd), dir_intensity=arr(di))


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
    )
