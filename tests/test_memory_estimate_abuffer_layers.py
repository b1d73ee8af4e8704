"""The A-buffer's memory estimate is the sum its documentation states (renderlab/plan.py:
``estimate_memory``): three stacked quads, two of them transparent, 1024 x 1024 at 4
samples, summed here from the documented record layouts and the scene's layer count."""

from __future__ import annotations

from renderlab.config.loader import scene_from_dict
from renderlab.plan import make_plan

QUAD = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]


def _stacked_quads(width=1024, height=1024, samples=4) -> dict:
    def quad(z, material):
        return {"shape": {"type": "polygons", "vertices": [[x, y, z] for x, y, _ in QUAD],
                          "faces": [[0, 1, 2, 3]]}, "material": material}

    return {"image": {"width": width, "height": height},
            "camera": {"type": "orthographic", "origin": [0, 0, 10], "target": [0, 0, 0],
                       "height": 3},
            "materials": {"opaque": {"kd": [0.8, 0.2, 0.2]},
                          "glass": {"kd": [0.2, 0.4, 0.9], "opacity": 0.5}},
            "objects": [quad(-1, "opaque"), quad(0, "glass"), quad(1, "glass")],
            "lights": [{"type": "ambient", "intensity": 1.0}],
            "render": {"visibility": "abuffer", "shading": "flat", "samples": samples}}


def test_abuffer_estimate_is_the_documented_sum():
    scene = scene_from_dict(_stacked_quads())
    memory = make_plan(scene).memory
    P, S = 1024 * 1024, 4
    N = P * S
    layers = 1 + 2 * 2                          # 1 + 2 per transparent object
    fragment = 4 + 4 + 2 * 4                    # prim int32, depth float32, 2 bary float32
    list_pixel = 8                              # pixel_start int64
    list_layer = 4 + 4 + 8 + 8                  # tri int32, face int32, z float64, mask uint64
    composite_layer = 4 + 8 + 16 + 12           # ids, weight, stacked fragments, colour, per
    #                                             layer and sample
    shading = (fragment * N + (list_pixel + list_layer * layers) * P + 4 * N
               + composite_layer * layers * N + (12 + 4) * P + (48 << 20))
    assert memory.layers == layers
    assert memory.stage == "shading" and memory.stages["shading"] == shading
    assert memory.bytes == shading and round(shading / 1e9, 2) == 1.12


def test_each_transparent_object_adds_two_layers_to_the_estimate():
    data = _stacked_quads(64, 64)
    opaque = {**data, "materials": {**data["materials"], "glass": {"kd": [0.2, 0.4, 0.9]}}}
    lists = [make_plan(scene_from_dict(d)).memory for d in (opaque, data)]
    assert [m.layers for m in lists] == [1, 5]
    per_layer = (lists[1].stages["shading"] - lists[0].stages["shading"]) / 4
    assert per_layer == (4 + 4 + 8 + 8) * 64 * 64 + (4 + 8 + 16 + 12) * 64 * 64 * 4
