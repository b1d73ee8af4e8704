"""The warm-up's tiny scene (16x12 pixels, every kind of light), also the lab's and the
cold-start benchmark's first render: one scene, so what the warm-up compiled is what
they load."""

from __future__ import annotations

__all__ = ["tiny_scene", "BOX_OBJ"]


def tiny_scene(visibility="zbuffer", shading="phong", samples=1, *, transparent=False,
               depth_cue=False, outputs=None, width=16, height=12, shadows="none",
               occlusion=False, emission=False) -> dict:
    """The warm-up's scene as a dict for :func:`renderlab.config.loader.scene_from_dict`."""
    objects = [
        {"name": "ball", "shape": {"type": "sphere", "subdivisions": 1}, "material": "red",
         "smooth": True, "transform": {"scale": 0.6, "translate": [-0.5, 0.6, 0]}},
        {"name": "box", "shape": {"type": "cube"}, "material": "blue",
         "transform": {"scale": 0.4, "rotate": {"axis": [0, 1, 0], "angle": 30},
                       "translate": [0.7, 0.4, 0]}},
        {"name": "floor", "shape": {"type": "plane", "size": [4, 4]}, "material": "floor"},
    ]
    if transparent:
        objects.append({"name": "glass", "shape": {"type": "plane", "size": [1.5, 1.5]},
                        "material": "glass",
                        "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90},
                                      "translate": [0, 0.6, 1.0]}})
    render = {"visibility": visibility, "shading": shading, "samples": samples}
    if depth_cue:
        render["depth_cue"] = {"near": 3, "far": 9, "min": 0.2, "max": 1.0}
    if shadows != "none":
        render["shadows"] = shadows
        render["shadow_map"] = {"size": 64, "pcf": 3}
    if occlusion:
        render["ambient_occlusion"] = {"rays": 4}
    data = {
        "image": {"width": width, "height": height, "background": [0.1, 0.1, 0.15]},
        "camera": {"type": "perspective", "origin": [0, 2, 5], "target": [0, 0.4, 0],
                   "fov": 40},
        "materials": {
            "red": {"kd": [0.8, 0.2, 0.1], "ks": 0.3, "shininess": 30},
            "blue": {"kd": [0.1, 0.2, 0.8]},
            "floor": {"kd": 0.6},
            "glass": {"kd": [0.3, 0.8, 0.4], "opacity": 0.5},
        },
        "objects": objects,
        "lights": [
            {"type": "ambient", "intensity": 0.2},
            {"type": "point", "position": [2, 3, 2], "intensity": 6,
             "attenuation": [1, 0, 0.5]},
            {"type": "directional", "direction": [-0.5, -1, -0.6], "intensity": 0.7},
            {"type": "area", "center": [0, 2.5, 0], "u": [1, 0, 0], "v": [0, 0, 0.5],
             "radiance": [4, 4, 4], "samples": 4},
        ],
        "render": render,
    }
    if outputs is not None:
        data["output"] = outputs
    if emission:
        data["materials"]["blue"]["emission"] = [0.5, 0.5, 1.0]
    return data


# A unit cube whose sides' two triangles are six faces apart (the first of each side, then
# the second), as a mesh file may order them.
BOX_OBJ = """\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3
f 5 6 7
f 1 2 6
f 4 8 7
f 1 5 8
f 2 3 7
f 1 3 2
f 5 7 8
f 1 6 5
f 4 7 3
f 1 8 4
f 2 7 6
"""
