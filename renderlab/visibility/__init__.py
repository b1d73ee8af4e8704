"""Hidden-surface methods: each ``method(geometry, camera, front_mask, samples)`` returns a
:class:`renderlab.raster.fragments.FragmentBuffer`.

``front_mask`` is a (nf,) bool array of the faces kept by back-face detection
(:func:`renderlab.visibility.backface.front_facing`, applied or not by the plan), or None
for no culling.
"""

from __future__ import annotations

from renderlab.visibility.backface_only import backface_only
from renderlab.visibility.zbuffer import zbuffer

__all__ = ["METHODS"]

#: name (``render.visibility``) -> method
METHODS: dict = {
    "backface_only": backface_only,
    "zbuffer": zbuffer,
}
