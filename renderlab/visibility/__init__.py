"""Hidden-surface methods, one package each (``backface_only`` one module), registered in
:data:`renderlab.registry.VISIBILITY`.

A method is ``run(geometry, camera, front_mask, samples, **options, **inputs)`` returning a
:class:`renderlab.raster.fragments.FragmentBuffer`. ``front_mask`` is a (nf,) bool array of
the faces kept by back-face detection (:func:`renderlab.visibility.backface.front_facing`,
applied or not by the plan), or None for no culling; ``options`` are the fields of the
method's options model (``render.<name>`` in the scene) and ``inputs`` what its ``needs``
name (``opacity`` for ``face_opacity``). See ``docs/internals.md``, "Adding a method".
"""

from __future__ import annotations

import importlib

from renderlab.registry import VISIBILITY

__all__ = ["METHODS"]

#: The registry line: one module per method, each declaring its ``METHOD``.
_MODULES = ("backface_only", "zbuffer", "scanline", "depth_sort", "area_subdivision", "abuffer",
            "ray_casting", "bsp_tree")

for _name in _MODULES:
    VISIBILITY.register(importlib.import_module(f"{__name__}.{_name}").METHOD)

#: name (``render.visibility``) -> :class:`~renderlab.registry.Method` (callable).
METHODS = VISIBILITY
