"""The run record (run.json): what was rendered, how, how long each stage took."""

from __future__ import annotations

import json
import platform
from importlib import metadata

__all__ = ["run_record", "library_versions"]

_LIBRARIES = ("renderlab", "numpy", "numba", "pydantic", "trimesh", "colour-science",
              "OpenEXR", "pillow", "mitsuba", "drjit")


def library_versions() -> dict:
    """Installed versions of the libraries that affect a render."""
    out = {"python": platform.python_version()}
    for name in _LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def run_record(result, outputs: dict) -> dict:
    """A JSON-ready dict describing ``result`` (a :class:`renderlab.pipeline.Result`)."""
    scene = result.scene
    return {
        "name": scene.name,
        "scene": scene.model_dump(mode="json"),
        "methods": {"visibility": result.plan.visibility,
                    "shading": list(result.plan.shading_methods),
                    "specular": result.plan.specular,
                    "backface_culling": result.plan.culling,
                    "samples": result.plan.samples},
        "plan": result.plan.as_dict(),
        "timings_s": {k: round(v, 6) for k, v in result.timings.items()},
        "total_s": round(sum(result.timings.values()), 6),
        "stats": json.loads(json.dumps(result.stats, default=_jsonable)),
        "outputs": outputs,
        "versions": library_versions(),
    }


def _jsonable(value):
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)
