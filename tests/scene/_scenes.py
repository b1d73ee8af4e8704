"""Helpers for building validated scenes in the tests (no YAML: the loader is separate)."""

from __future__ import annotations

from renderlab.config.schema import Scene


def make_scene(*objects, materials=None):
    """A minimal valid Scene holding ``objects`` (dicts as in the scene file)."""
    return Scene.model_validate({
        "image": {"width": 16, "height": 16},
        "camera": {"type": "perspective", "origin": [0, 0, 10], "target": [0, 0, 0]},
        "materials": materials or {"m": {}},
        "objects": [dict({"material": next(iter(materials or {"m": {}}))}, **o)
                    for o in objects],
    })
