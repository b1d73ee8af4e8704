"""renderlab: the classic visible-surface, illumination and shading algorithms, measured.

The notebook API is three names::

    scene = renderlab.load_scene("configs/spheres-shading.yaml", ["render.shading=gouraud"])
    result = renderlab.render(scene)      # image, depth, fragments, timings, plan
"""

from renderlab.config.loader import load_scene
from renderlab.errors import NotAvailableYet, RenderlabError, SceneError
from renderlab.pipeline import Result, render

__all__ = ["load_scene", "render", "Result", "RenderlabError", "SceneError", "NotAvailableYet"]
__version__ = "0.1.0"
