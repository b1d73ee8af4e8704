"""renderlab: the classic visible-surface, illumination and shading algorithms, measured.

The notebook API is three names::

    scene = renderlab.load_scene("configs/spheres-shading.yaml", ["render.shading=gouraud"])
    result = renderlab.render(scene)      # image, depth, fragments, timings, plan
"""

import importlib
import os

# numba's OpenMP threads spin after each parallel region by default (OMP_WAIT_POLICY
# active), holding a core that the main thread's serial steps, llvmpipe in the benchmark or
# other processes then lack; on a loaded 2-core machine that cost more than the kernels.
# They sleep instead unless the environment says otherwise (read when numba starts its
# threads, at the first parallel kernel; see renderlab/_threads.py).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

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
