"""renderlab: the classic visible-surface, illumination and shading algorithms, measured.

The notebook API is three names::

    scene = renderlab.load_scene("configs/spheres-shading.yaml", ["render.shading=gouraud"])
    result = renderlab.render(scene)      # image, depth, fragments, timings, plan
"""

import importlib

from renderlab.errors import NotAvailableYet, RenderlabError, SceneError

__all__ = ["load_scene", "render", "Result", "RenderlabError", "SceneError", "NotAvailableYet"]
__version__ = "0.1.0"

# Imported on first use, so that importing a low-level package (renderlab.reference,
# renderlab.metrics) does not pull in the pipeline above it.
_LAZY = {"load_scene": "renderlab.config.loader", "render": "renderlab.pipeline",
         "Result": "renderlab.pipeline"}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'renderlab' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))
