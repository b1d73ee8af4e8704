"""Scene configuration: the schema, the YAML loader and command-line overrides.

>>> from renderlab.config import load_scene
>>> scene = load_scene("configs/spheres-shading.yaml", ["render.shading=gouraud"])  # doctest: +SKIP
"""

from renderlab.config.loader import (
    load_scene,
    scene_dir,
    scene_from_dict,
    scene_source,
    validate_files,
)
from renderlab.config.overrides import apply_overrides
from renderlab.config.schema import Scene

__all__ = ["load_scene", "scene_from_dict", "scene_dir", "scene_source", "validate_files",
           "apply_overrides", "Scene"]
