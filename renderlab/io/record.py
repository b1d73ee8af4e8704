"""The run record (run.json): what was rendered, how, how long each stage took."""

from __future__ import annotations

import hashlib
import json
import platform
from importlib import metadata
from pathlib import Path

from renderlab.color.cmyk import CONVERSION

__all__ = ["run_record", "library_versions", "color_record", "files_read"]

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


def run_record(result, outputs: dict, write_s: float | None = None, timing=None) -> dict:
    """A JSON-ready dict describing ``result`` (a :class:`renderlab.pipeline.Result`).

    ``write_s``, the seconds spent writing the image files, is recorded as the ``write``
    stage when given. ``timing`` (:class:`renderlab.timing.RenderTiming`), the render
    measured warm and repeated, goes into ``timing`` with the write time beside it; without
    it ``timing`` holds this one render's call, not repeated.
    """
    from renderlab.timing import RenderTiming, threads

    if timing is None:
        timing = RenderTiming(None, {}, sum(result.timings.values()), None, threads())
    if write_s is not None:
        timing = timing.with_write(write_s)
    scene = result.scene
    timings = dict(result.timings)
    if write_s is not None:
        timings["write"] = write_s
    return {
        "name": scene.name,
        "scene": scene.model_dump(mode="json"),
        "methods": {"visibility": result.plan.visibility,
                    "shading": list(result.plan.shading_methods),
                    "specular": result.plan.specular,
                    "backface_culling": result.plan.culling,
                    "samples": result.plan.samples},
        "plan": result.plan.as_dict(),
        "timings_s": {k: round(v, 6) for k, v in timings.items()},
        "total_s": round(sum(timings.values()), 6),
        "timing": timing.as_dict(),
        "stats": json.loads(json.dumps(result.stats, default=_jsonable)),
        "color": color_record(scene.output.color_model),
        "outputs": outputs,
        "files_read": files_read(scene),
        "versions": library_versions(),
    }


def color_record(model: str) -> dict:
    """How the image files encode colour: the sRGB PNG always, the CMYK conversion too."""
    if model == "cmyk":
        return dict(CONVERSION)
    return {"model": "rgb", "encoding": "sRGB (colour.cctf_encoding), linear values clamped "
                                        "to [0, 1] first", "quantization": "8-bit, round"}


def _jsonable(value):
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def _digest(path: Path) -> dict:
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return {"path": str(path), "sha256": h.hexdigest(), "bytes": size}


def files_read(scene) -> list:
    """Every file the render read: the scene file, each mesh file and the files a mesh
    refers to (an OBJ's material library, a glTF's buffers), each with its resolved
    absolute ``path``, ``sha256`` and size in ``bytes``, the scene ``field`` that named it,
    and ``outside_scene_folder``: true for a file not below the scene file's folder (an
    absolute or ``../`` path; the command line reads them, this says so). Mesh hashes are of
    the bytes the loader read (``scene/shapes/meshfile.py: files_read``); a file it has no
    note of is hashed now."""
    from renderlab.scene.shapes.meshfile import files_read as mesh_reads

    folder = Path(scene.base_dir).resolve()
    out, seen = [], set()

    def add(entry: dict, field: str) -> None:
        if entry["path"] in seen:
            return
        seen.add(entry["path"])
        out.append({**entry, "field": field,
                    "outside_scene_folder": not Path(entry["path"]).is_relative_to(folder)})

    if scene.source is not None:
        try:
            add(_digest(Path(scene.source).resolve()), "scene")
        except OSError:
            pass
    for i, obj in enumerate(scene.objects):
        if getattr(obj.shape, "type", None) != "mesh":
            continue
        field = f"objects[{i}].shape.path"
        entries = mesh_reads(obj.shape.path, folder)
        if not entries:
            target = Path(obj.shape.path).expanduser()
            target = (target if target.is_absolute() else folder / target).resolve()
            try:
                entries = [_digest(target)]
            except OSError:
                entries = []
        for k, entry in enumerate(entries):
            add(entry, field if k == 0 else f"{field} (referenced by the mesh)")
    return out
