"""Shading: the course's illumination model under flat, Gouraud, Phong and fast Phong shading.

Each shading method is one module (or a package: fast Phong), registered in
:data:`renderlab.registry.SHADING`::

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
record (``polygons_lit``, ``vertices_lit`` or ``samples_lit``). A method with an options
model (fast Phong's ``implementation``) also takes its fields as keywords, read from
``render.<method>``.

The stage itself (per-object methods, compositing fragment lists) is
:func:`renderlab.shading.stage.shade`. The illumination model, the two-sided convention and
the packed tables the kernels read are in :mod:`renderlab.shading.illumination`.
"""

from __future__ import annotations

import importlib

from renderlab.registry import SHADING

__all__ = ["METHODS"]

#: The registry line: one module per method, each declaring its ``METHOD``.
_MODULES = ("flat", "gouraud", "phong", "fast_phong")

for _name in _MODULES:
    SHADING.register(importlib.import_module(f"{__name__}.{_name}").METHOD)

#: name (``render.shading``) -> :class:`~renderlab.registry.Method` (callable).
METHODS = SHADING
