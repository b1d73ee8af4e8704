"""Shading: the course's illumination model under flat, Gouraud and Phong shading.

``METHODS`` maps each shading method's name (``render.shading``) to a function::

    method(fragments, geometry, camera, materials, lights, specular="phong", *, stats=None)
        -> (H, W, 3) float32

taking the visibility stage's :class:`~renderlab.raster.fragments.FragmentBuffer`, the
:class:`~renderlab.scene.geometry.Geometry`, the
:class:`~renderlab.scene.camera.CameraModel`, the
:class:`~renderlab.scene.lights.MaterialTable` and
:class:`~renderlab.scene.lights.LightTable`, and ``specular`` ("phong" or "blinn"). The
result is linear RGB, unclamped, averaged over the S samples of each pixel with uncovered
samples counting 0: composite the background with ``fragments.coverage`` as alpha. Only
visible fragments are shaded. ``stats``, if given a dict, receives counters for the run
record (``polygons_lit``, ``vertices_lit`` or ``samples_lit``).

The illumination model, the two-sided convention and the packed tables the kernels read
are in :mod:`renderlab.shading.illumination`.
"""

from __future__ import annotations

from .flat import shade_flat
from .gouraud import shade_gouraud
from .phong import shade_phong

__all__ = ["METHODS", "shade_flat", "shade_gouraud", "shade_phong"]

#: Shading methods by name. ``fast_phong`` is not here yet.
METHODS = {
    "flat": shade_flat,
    "gouraud": shade_gouraud,
    "phong": shade_phong,
}
