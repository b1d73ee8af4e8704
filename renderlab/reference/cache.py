"""The reference cache: ``references/<name>/`` keyed by a content hash.

The hash covers everything that changes the reference image: the geometry's arrays
(bytes), materials, lights (not an area light's ``samples``: the reference integrates the
rectangle), objects (shapes and transforms: ``analytic`` reads them), camera, image size
and background, the specular model, ``scene.reference`` (kind, spp, variant, max_depth),
``render.depth_cue`` when it is set (the reference applies the same
blend to its own depth; an unset cue adds nothing, so older hashes stay valid),
:data:`CONVENTIONS_VERSION` and the mitsuba / drjit versions. It leaves out what only
renderlab's own render reads (visibility method, shading method, samples, outputs).

A reference folder holds ``reference.exr`` (linear RGBA, composited over the background),
``aov.exr`` (pixel-centre ``Z`` = depth along the camera's forward axis, ``P.*`` position,
``N.*`` shading and ``Ng.*`` geometric normal, ``id`` object index or -1, ``terminator``),
``stderr.exr`` (per-pixel standard error of the mean, from independent sample batches) and
``meta.json``. Every file is written to a temporary name and moved into place
(``os.replace``); ``meta.json`` goes last, so a folder whose meta hash matches is complete.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CONVENTIONS_VERSION", "ReferenceResult", "ReferenceImages", "reference_hash",
           "make_reference", "load_reference", "reference_dir", "atomic_write_bytes"]

#: Bump when renderlab's shading conventions or the reference pipeline change what a
#: reference holds (two-sided flip, spec 0 where N.L <= 0, units, AOV meanings, ...).
CONVENTIONS_VERSION = "textbook-1"

_FILES = ("reference.exr", "aov.exr", "stderr.exr", "meta.json")


@dataclass(frozen=True)
class ReferenceResult:
    """What :func:`make_reference` did.

    Attributes
    ----------
    status : {"cached", "rendered"}
    path : pathlib.Path
        The reference folder.
    meta : dict
        Contents of ``meta.json``.
    """

    status: str
    path: Path
    meta: dict


@dataclass(frozen=True)
class ReferenceImages:
    """A loaded reference.

    Attributes
    ----------
    rgb : (H, W, 3) float32
        Linear RGB over the background.
    alpha : (H, W) float32
        Box-filtered coverage.
    stderr : (H, W, 3) float32
        Standard error of ``rgb`` (0 where nothing is random).
    depth : (H, W) float32
        Distance along the camera's forward axis at the pixel centre; inf on background.
    position, normal, geo_normal : (H, W, 3) float32
        At the pixel centre (normals as Mitsuba reports them, not flipped to the viewer).
    object_id : (H, W) int32
        Scene object index seen through the pixel centre, -1 for background.
    terminator : (H, W) bool
        Shading and geometric normals disagree about facing a light (mask these when
        comparing with Mitsuba's own BSDFs, i.e. ``kind: physical``).
    meta : dict
    path : pathlib.Path or None
    """

    rgb: np.ndarray
    alpha: np.ndarray
    stderr: np.ndarray
    depth: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    geo_normal: np.ndarray
    object_id: np.ndarray
    terminator: np.ndarray
    meta: dict
    path: Path | None = None


# --------------------------------------------------------------------------- hashing
def _dump(model):
    return model.model_dump(mode="json") if hasattr(model, "model_dump") else model


def _light(light) -> dict:
    """A light as the reference sees it: an area light's ``samples`` (renderlab's number of
    sub-lights) is left out, since the reference integrates the rectangle itself."""
    d = _dump(light)
    if d.get("type") == "area":
        d.pop("samples", None)
    return d


def _hash_inputs(scene) -> dict:
    from renderlab.reference.variant import versions

    objects = []
    for o in scene.objects:
        d = _dump(o)
        d.pop("name", None)
        d.pop("shading", None)  # renderlab's method choice, not the ground truth
        objects.append(d)
    image = _dump(scene.image)
    image.pop("max_side", None)
    camera = _dump(scene.camera)
    if not camera.get("fit"):  # unset: scenes written before camera.fit keep their hash
        camera.pop("fit", None)
    inputs = {"conventions": CONVENTIONS_VERSION, "versions": versions(), "image": image,
              "camera": camera,
              "materials": {k: _dump(v) for k, v in sorted(scene.materials.items())},
              "objects": objects, "lights": [_light(x) for x in scene.lights],
              "specular": scene.render.specular, "reference": _dump(scene.reference)}
    if scene.render.depth_cue is not None:  # only when set: unset scenes keep their hash
        inputs["depth_cue"] = _dump(scene.render.depth_cue)
    return inputs


_GEOMETRY_ARRAYS = ("vertices", "normals", "faces", "face_object", "face_material",
                    "object_smooth")


def _with_vertex_normals(scene, geometry):
    """``geometry``, or the scene's full build when the render skipped vertex normals
    (a flat-shaded scene's ``Geometry.vertex_normals`` is False): Mitsuba shades smooth
    objects with them, and the hash must be that of the full geometry."""
    if getattr(geometry, "vertex_normals", True):
        return geometry
    from renderlab.scene.build import build_geometry

    return build_geometry(scene, scene.base_dir)


def reference_hash(scene, geometry) -> str:
    """sha256 hex digest of everything that affects the reference of ``scene``."""
    geometry = _with_vertex_normals(scene, geometry)
    h = hashlib.sha256()
    h.update(json.dumps(_hash_inputs(scene), sort_keys=True).encode())
    for name in _GEOMETRY_ARRAYS:
        a = np.ascontiguousarray(getattr(geometry, name))
        h.update(f"|{name}:{a.dtype.str}:{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


# --------------------------------------------------------------------------- files
def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and ``os.replace``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _write_exr(path: Path, channels: dict) -> None:
    import OpenEXR

    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.exr")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(header, {k: np.ascontiguousarray(v, np.float32) for k, v in channels.items()}
                 ).write(str(tmp))
    os.replace(tmp, path)


def _read_exr(path: Path) -> dict:
    import OpenEXR

    f = OpenEXR.File(str(path))
    return {k: np.array(v.pixels) for k, v in f.channels().items()}


def reference_dir(scene, out_root="references", name: str | None = None) -> Path:
    """``out_root/<name>``; ``name`` defaults to ``scene.name``, made one folder name
    inside ``out_root`` (:func:`renderlab.io.outputs.output_folder_name`)."""
    from renderlab.io.outputs import output_folder_name

    name = name or scene.name
    if not name:
        raise ValueError("the scene has no name: pass name=")
    return Path(out_root) / output_folder_name(name)


def _read_meta(path: Path) -> dict | None:
    try:
        return json.loads((path / "meta.json").read_text())
    except (OSError, ValueError):
        return None


@contextlib.contextmanager
def _locked(path: Path):
    """Hold an exclusive lock on ``<parent>/.<name>.lock``: concurrent jobs of one sweep that
    share a reference render it once; the others wait, then find it cached."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.parent / f".{path.name}.lock", "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def make_reference(scene, geometry, out_root="references", *, name: str | None = None,
                   force: bool = False, timeout: float | None = None) -> ReferenceResult:
    """Render ``scene``'s Mitsuba reference into ``out_root/<name>/`` unless it is current.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
        ``scene.reference`` gives kind, spp, variant, max_depth.
    geometry : renderlab.scene.geometry.Geometry
    out_root : str or Path
    name : str, optional
        Folder name; default ``scene.name``.
    force : bool
        Render even when the stored hash matches.

    Returns
    -------
    ReferenceResult
        ``status`` is ``"cached"`` when the folder already held this hash (nothing was
        rendered), ``"rendered"`` otherwise.
    """
    path = reference_dir(scene, out_root, name)
    geometry = _with_vertex_normals(scene, geometry)
    digest = reference_hash(scene, geometry)
    with _locked(path):
        return _make_locked(scene, geometry, path, digest, force, timeout)


def _make_locked(scene, geometry, path: Path, digest: str, force: bool, timeout):
    from renderlab.reference.render import WORKER_TIMEOUT, render_job

    meta = _read_meta(path)
    if (not force and meta is not None and meta.get("hash") == digest
            and all((path / f).exists() for f in _FILES)):
        return ReferenceResult("cached", path, meta)
    t0 = time.perf_counter()
    arrays, info = render_job(scene, geometry, timeout=timeout or WORKER_TIMEOUT)
    path.mkdir(parents=True, exist_ok=True)
    rgba = np.concatenate([arrays["rgb"], arrays["alpha"][..., None]], -1)
    _write_exr(path / "reference.exr", {"RGBA": rgba})
    _write_exr(path / "stderr.exr", {"RGB": arrays["stderr"]})
    aov = {"Z": arrays["depth"], "id": arrays["object_id"],
           "terminator": arrays["terminator"]}
    for key, prefix in (("position", "P"), ("normal", "N"), ("geo_normal", "Ng")):
        for k, axis in enumerate("XYZ"):
            aov[f"{prefix}.{axis}"] = arrays[key][..., k]
    _write_exr(path / "aov.exr", aov)
    from renderlab.reference.variant import versions

    meta = {"hash": digest, "name": path.name, "kind": scene.reference.kind,
            "variant": info["variant"], "variant_requested": scene.reference.variant,
            "spp": info["spp"], "spp_requested": scene.reference.spp,
            "batches": info["batches"], "max_depth": scene.reference.max_depth,
            "width": scene.image.width, "height": scene.image.height,
            "analytic_objects": info["analytic_objects"], "mesh_objects": info["mesh_objects"],
            "ambient": "omitted (path tracing computes indirect light)"
            if scene.reference.kind == "physical" else "Ia * Ka at the first hit",
            "conventions": CONVENTIONS_VERSION, "versions": versions(),
            **({"depth_cue": info["depth_cue"]} if "depth_cue" in info else {}),
            "seconds": {**info["seconds"], "make_reference": time.perf_counter() - t0},
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    atomic_write_bytes(path / "meta.json", json.dumps(meta, indent=2).encode())
    return ReferenceResult("rendered", path, meta)


def load_reference(path) -> ReferenceImages:
    """Read a reference folder written by :func:`make_reference`."""
    path = Path(path)
    meta = json.loads((path / "meta.json").read_text())
    ref = _read_exr(path / "reference.exr")
    if "RGBA" in ref:
        rgb, alpha = ref["RGBA"][..., :3], ref["RGBA"][..., 3]
    else:
        rgb, alpha = ref["RGB"], ref.get("A", np.ones(ref["RGB"].shape[:2], np.float32))
    err = _read_exr(path / "stderr.exr")["RGB"]
    aov = _read_exr(path / "aov.exr")

    def vec(prefix):
        return np.stack([aov[f"{prefix}.{a}"] for a in "XYZ"], -1)

    return ReferenceImages(rgb=rgb, alpha=alpha, stderr=err, depth=aov["Z"],
                           position=vec("P"), normal=vec("N"), geo_normal=vec("Ng"),
                           object_id=np.rint(aov["id"]).astype(np.int32),
                           terminator=aov["terminator"] > 0.5, meta=meta, path=path)
