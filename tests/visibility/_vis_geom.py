"""Re-export of the shared test helpers in ``tests/raster/_geom.py``."""

import importlib.util
from pathlib import Path

_path = Path(__file__).resolve().parents[1] / "raster" / "_geom.py"
_spec = importlib.util.spec_from_file_location("_renderlab_test_geom", _path)
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)

make_geometry = _mod.make_geometry
pixel_ortho = _mod.pixel_ortho
raster_to_world = _mod.raster_to_world
look_at = _mod.look_at
pixel_rays = _mod.pixel_rays
raycast = _mod.raycast
point_in_triangles_count = _mod.point_in_triangles_count
