"""The scenes ``make bench`` renders, by name, each a validated Scene.

* ``sphere-20k``, ``sphere-1m``: ``configs/bench/sphere-20k.yaml`` (icosphere, 20,480
  triangles) and ``sphere-1m.yaml`` (1,310,720), 1024x1024, one point light, Phong.
* ``objects-100``: a 10 x 10 grid of small spheres, cubes, tori, cylinders and cones
  (one material, so llvmpipe can draw it too), 1024x1024: per-object overhead.
* ``uv-sphere``: the sphere-20k scene with a UV sphere of about ``triangles`` triangles
  (stacks s, slices 2 s: 4 s^2 - 4 s triangles) for the triangle-count scaling.

Every scene takes ``width``/``height`` and ``visibility``/``shading`` overrides.
"""

from __future__ import annotations

import math
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = {"sphere-20k": ROOT / "configs/bench/sphere-20k.yaml",
           "sphere-1m": ROOT / "configs/bench/sphere-1m.yaml"}
NAMES = ("sphere-20k", "sphere-1m", "objects-100", "uv-sphere")

_SHAPES = ({"type": "sphere", "subdivisions": 2}, {"type": "cube"},
           {"type": "torus", "major": 0.8, "minor": 0.3, "segments": 16, "rings": 8},
           {"type": "cylinder", "segments": 16}, {"type": "cone", "segments": 16})


def objects_100() -> dict:
    """The 100-object scene as scene-file data."""
    objects = []
    for i in range(100):
        r, c = divmod(i, 10)
        objects.append({"name": f"o{i}", "shape": dict(_SHAPES[i % len(_SHAPES)]),
                        "material": "grey", "smooth": True,
                        "transform": {"scale": 0.4, "rotate": {"axis": [1, 1, 0],
                                                                "angle": 7.0 * i},
                                      "translate": [c - 4.5, r - 4.5, -0.3 * ((r + c) % 3)]}})
    return {"name": "objects-100", "image": {"width": 1024, "height": 1024},
            "camera": {"type": "perspective", "origin": [0, -2, 13], "target": [0, 0, 0],
                       "fov": 45},
            "materials": {"grey": {"kd": 0.7, "ks": 0.3, "shininess": 32}},
            "objects": objects,
            "lights": [{"type": "ambient", "intensity": 0.05},
                       {"type": "point", "position": [4, 6, 12], "intensity": 120}],
            "render": {"visibility": "zbuffer", "shading": "phong"}}


def uv_stacks(triangles: int) -> int:
    """Stacks s of a UV sphere with slices 2 s and about ``triangles`` triangles."""
    return max(2, round((1 + math.sqrt(1 + triangles)) / 2))


def build(name: str, *, width: int = 1024, height: int = 1024, visibility: str = "zbuffer",
          shading: str = "phong", triangles: int | None = None):
    """The Scene ``name`` (see the module docstring) with the given image and methods."""
    import renderlab
    from renderlab.config.loader import scene_from_dict

    over = [f"image.width={width}", f"image.height={height}",
            f"render.visibility={visibility}", f"render.shading={shading}"]
    if name in CONFIGS:
        return renderlab.load_scene(CONFIGS[name], over)
    if name == "uv-sphere":
        s = uv_stacks(int(triangles))
        return renderlab.load_scene(CONFIGS["sphere-20k"], over + [
            f"objects[0].shape={{type: uv_sphere, stacks: {s}, slices: {2 * s}}}"])
    if name == "objects-100":
        d = objects_100()
        d["image"] = {"width": width, "height": height}
        d["render"] = {"visibility": visibility, "shading": shading}
        return scene_from_dict(d)
    raise ValueError(f"unknown bench scene {name!r} (one of {', '.join(NAMES)})")
