"""Hidden-surface methods: each ``method(geometry, camera, front_mask, samples)`` returns a
:class:`renderlab.raster.fragments.FragmentBuffer`.

``front_mask`` is a (nf,) bool array of the faces kept by back-face detection
(:func:`renderlab.visibility.backface.front_facing`, applied or not by the plan), or None
for no culling. Method-specific options (``split`` for depth_sort, ``opacity`` for the
A-buffer) are keyword arguments the pipeline passes from the scene.
"""

from __future__ import annotations

from renderlab.visibility.abuffer import abuffer
from renderlab.visibility.area_subdivision import area_subdivision
from renderlab.visibility.backface_only import backface_only
from renderlab.visibility.depth_sort import depth_sort
from renderlab.visibility.scanline import scanline
from renderlab.visibility.zbuffer import zbuffer

__all__ = ["METHODS"]

#: name (``render.visibility``) -> method
METHODS: dict = {
    "backface_only": backface_only,
    "zbuffer": zbuffer,
    "scanline": scanline,
    "depth_sort": depth_sort,
    "area_subdivision": area_subdivision,
    "abuffer": abuffer,
}
