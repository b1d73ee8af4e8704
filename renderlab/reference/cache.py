"""The reference cache: ``references/<name>/`` keyed by a content hash.

The hash covers everything that changes the reference image: the geometry's arrays
(bytes), materials, lights (not an area light's ``samples``: the reference integrates the
rectangle), objects (shapes and transforms: ``analytic`` reads them), camera, image size
and background, the specular model, ``scene.reference`` (kind, spp, variant, max_depth),
``render.depth_cue`` when it is set (the reference applies the same
blend to its own depth; an unset cue adds nothing, so older hashes stay valid), the lights
that cast shadows when any does (the textbook reference casts shadow rays to them),
for the path-traced kinds whether emissive materials become Mitsuba emitters (only when
some material glows), :data:`CONVENTIONS_VERSION` and the mitsuba / drjit versions. It
leaves out what only renderlab's own render reads (visibility method, shading method,
samples, outputs).

A reference folder holds ``reference.exr`` (linear RGBA, composited over the background),
``aov.exr`` (pixel-centre ``Z`` = depth along the camera's forward axis, ``P.*`` position,
``N.*`` shading and ``Ng.*`` geometric normal, ``id`` object index or -1, ``terminator``),
``stderr.exr`` (per-pixel standard error of the mean, from independent sample batches) and
``meta.json``. Every file is written to a temporary name and moved into place
(``os.replace``); ``meta.json`` goes last, so a folder whose meta hash matches is complete.

A cached reference cannot lie: ``meta.json``'s ``checksums`` holds the sha256 of each EXR
file's bytes, and :func:`load_reference` checks them, then every channel's presence and
size (``width`` x ``height``) and that no value is NaN (and none infinite but the
background's depth). A reference whose ``meta.json`` has no ``checksums`` (the committed
ones) is checked by its arrays alone, and never rewritten for it.
A reference that fails is :class:`ReferenceUnusable` (a :class:`RenderlabError`: one line
saying what is wrong and how to render it again); :func:`make_reference` drops it and
renders it again, saying so once on stderr, when the folder is writable.

Reading a current reference needs no write access: the lock (``.<name>.lock`` beside the
folder, which makes concurrent jobs needing one reference render it once) is taken only
to render.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from renderlab.errors import RenderlabError
from renderlab.io.job import file_sha256

__all__ = ["CONVENTIONS_VERSION", "ReferenceResult", "ReferenceImages", "reference_hash",
           "make_reference", "load_reference", "reference_dir", "atomic_write_bytes",
           "ReferenceUnusable"]

#: Bump when renderlab's shading conventions or the reference pipeline change what a
#: reference holds (two-sided flip, spec 0 where N.L <= 0, units, AOV meanings, ...).
CONVENTIONS_VERSION = "textbook-1"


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
    images : ReferenceImages or None
        The reference as read and checked when it was found cached (callers pass it on
        rather than reading the files again).
    """

    status: str
    path: Path
    meta: dict
    images: "ReferenceImages | None" = field(default=None, repr=False, compare=False)


class ReferenceUnusable(RenderlabError):
    """A reference folder that is missing, incomplete or corrupt.

    Parameters
    ----------
    path : pathlib.Path
        The reference folder.
    problem : str
        What is wrong, e.g. ``"aov.exr is missing"``.
    missing : bool
        Nothing (or no ``meta.json``) is there, rather than something broken.
    """

    def __init__(self, path, problem: str, missing: bool = False):
        self.path, self.problem, self.missing = Path(path), problem, missing
        state = "missing" if missing else "corrupt"
        super().__init__(f"reference {self.path}/ is {state} ({problem}); render it again "
                         f"with `renderlab reference SCENE --force --root {self.path.parent}`")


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
        comparing with Mitsuba's own BSDFs, i.e. ``kind: physical`` or ``direct``).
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
    sub-lights) and ``sampling`` (how renderlab computes its diffuse term) are left out,
    since the reference integrates the rectangle itself."""
    d = _dump(light)
    if d.get("type") == "area":
        d.pop("samples", None)
        d.pop("sampling", None)
        if d.get("from_object") is None:  # a given rectangle: hashed as it always was
            d.pop("from_object", None)
    d.pop("shadows", None)  # how renderlab finds shadows; whether: see _hash_inputs
    return d


def _material(material) -> dict:
    """A material as the reference sees it; no emission is no key (scenes without any
    keep their hash)."""
    d = _dump(material)
    if not any(d.get("emission") or ()):
        d.pop("emission", None)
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
              "materials": {k: _material(v) for k, v in sorted(scene.materials.items())},
              "objects": objects, "lights": [_light(x) for x in scene.lights],
              "specular": scene.render.specular, "reference": _dump(scene.reference)}
    if scene.render.depth_cue is not None:  # only when set: unset scenes keep their hash
        inputs["depth_cue"] = _dump(scene.render.depth_cue)
    from renderlab.reference.convert import shadow_mode

    shadowed = [i for i, light in enumerate(scene.lights)
                if light.type != "ambient" and shadow_mode(scene, light) != "none"]
    if shadowed:  # the textbook reference casts shadow rays to these lights
        inputs["shadowed_lights"] = shadowed
    if scene.render.ambient_occlusion is not None:  # and hides the ambient term
        inputs["ambient_occlusion_distance"] = scene.render.ambient_occlusion.distance
    from renderlab.reference.convert import shows_emitters

    if shows_emitters(scene, scene.reference.kind):
        # path-traced references made before emission became an emitter lack the glow
        inputs["emission_emitters"] = "area"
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


_EXR_FILES = ("reference.exr", "aov.exr", "stderr.exr")
#: The channels each file must hold (``reference.exr``: RGBA, or RGB with an optional A).
_AOV_CHANNELS = ("Z", "id", "terminator") + tuple(f"{p}.{a}" for p in ("P", "N", "Ng")
                                                  for a in "XYZ")


def reference_dir(scene, out_root="references", name: str | None = None) -> Path:
    """``out_root/<name>``; ``name`` defaults to ``scene.name``, made one folder name
    inside ``out_root`` (:func:`renderlab.io.outputs.output_folder_name`)."""
    from renderlab.io.outputs import output_folder_name

    name = name or scene.name
    if not name:
        raise ValueError("the scene has no name: pass name=")
    return Path(out_root) / output_folder_name(name)


def _read_meta(path: Path) -> dict | None:
    """``meta.json`` as a mapping, or None when missing, unreadable or not a mapping."""
    try:
        meta = json.loads((path / "meta.json").read_text())
    except (OSError, ValueError):
        return None
    return meta if isinstance(meta, dict) else None


@contextlib.contextmanager
def _locked(path: Path, problem: "ReferenceUnusable | None" = None):
    """Hold an exclusive lock on ``<parent>/.<name>.lock``: concurrent jobs of one sweep that
    share a reference render it once; the others wait, then find it cached. Taken only to
    render (a current reference is read without it); ``problem`` is why the cached one
    could not be used, for the message when the folder is not writable."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        f = open(path.parent / f".{path.name}.lock", "a")
    except OSError as exc:
        what = (f"is corrupt ({problem.problem})" if problem is not None
                else "is missing or out of date")
        raise RenderlabError(f"reference {path}/ {what} and cannot be rendered there: "
                             f"{path.parent} is not writable ({exc.strerror or exc}); "
                             f"render it with `renderlab reference SCENE --force --root DIR` "
                             f"into a folder you can write") from None
    with f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


#: What stands in for the course's ambient term, per kind (``meta.json``'s ``ambient``).
_AMBIENT = {"physical": "omitted (path tracing computes indirect light)",
            "direct": "omitted (direct light only: no ambient, no indirect light)"}


def _warn(text: str) -> None:
    print(f"renderlab: warning: {text}", file=sys.stderr, flush=True)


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
    found = None if force else _cached(scene, path, digest)
    if isinstance(found, ReferenceResult):
        return found
    with _locked(path, found):
        return _make_locked(scene, geometry, path, digest, force, timeout)


def _cached(scene, path: Path, digest: str):
    """The current reference of ``scene`` at ``path`` as a "cached" result; else None
    (missing or of another hash) or the :class:`ReferenceUnusable` that rejected it."""
    meta = _read_meta(path)
    if meta is None or meta.get("hash") != digest:
        return None
    try:
        images = load_reference(path)
        want = (scene.image.height, scene.image.width)
        if images.rgb.shape[:2] != want:
            raise ReferenceUnusable(path, f"its images are {images.rgb.shape[1]}x"
                                          f"{images.rgb.shape[0]}, the scene's "
                                          f"{want[1]}x{want[0]}")
    except ReferenceUnusable as exc:
        return exc
    return ReferenceResult("cached", path, images.meta, images)


def _make_locked(scene, geometry, path: Path, digest: str, force: bool, timeout):
    from renderlab.reference.render import WORKER_TIMEOUT, render_job

    if not force:      # rendered by another process while this one waited for the lock?
        found = _cached(scene, path, digest)
        if isinstance(found, ReferenceResult):
            return found
        if found is not None:
            _warn(f"reference {path}/ is corrupt ({found.problem}); dropped, rendering it "
                  f"again")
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
            "batches": info["batches"], "max_depth": info.get("max_depth"),
            "width": scene.image.width, "height": scene.image.height,
            "analytic_objects": info["analytic_objects"], "mesh_objects": info["mesh_objects"],
            "ambient": _AMBIENT.get(scene.reference.kind, "Ia * Ka at the first hit"),
            "conventions": CONVENTIONS_VERSION, "versions": versions(),
            **({"depth_cue": info["depth_cue"]} if "depth_cue" in info else {}),
            "seconds": {**info["seconds"], "make_reference": time.perf_counter() - t0},
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "checksums": {f: file_sha256(path / f) for f in _EXR_FILES}}
    atomic_write_bytes(path / "meta.json", json.dumps(meta, indent=2).encode())
    return ReferenceResult("rendered", path, meta)


def _read_checked(path: Path, name: str, checksums) -> dict:
    """The channels of ``path/name``, its checksum checked first when ``meta.json`` has one
    (a reference from before checksums has none: its arrays alone are checked)."""
    file = path / name
    if not file.is_file():
        raise ReferenceUnusable(path, f"{name} is missing")
    if checksums is not None:
        want = checksums.get(name) if isinstance(checksums, dict) else None
        try:
            got = file_sha256(file)
        except OSError as exc:
            raise ReferenceUnusable(path, f"{name}: cannot be read "
                                          f"({exc.strerror or exc})") from None
        if got != want:
            raise ReferenceUnusable(path, f"{name}: its sha256 differs from the one in "
                                          f"meta.json (changed or truncated since written)")
    try:
        channels = _read_exr(file)
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises RuntimeError, ValueError, ...
        raise ReferenceUnusable(path, f"{name}: not a readable EXR file "
                                      f"({type(exc).__name__})") from None
    return channels


def _checked_channels(path: Path, meta: dict) -> dict:
    """Every channel the reference needs, as ``{(file, channel): array}``, each checked for
    size and NaN; raises :class:`ReferenceUnusable`."""
    checksums = meta.get("checksums")
    found = {}
    for name in _EXR_FILES:
        channels = _read_checked(path, name, checksums)
        if name == "reference.exr" and "RGBA" not in channels and "RGB" not in channels:
            raise ReferenceUnusable(path, f"{name} has no RGBA nor RGB channel")
        need = {"aov.exr": _AOV_CHANNELS, "stderr.exr": ("RGB",)}.get(name, ())
        lost = [c for c in need if c not in channels]
        if lost:
            raise ReferenceUnusable(path, f"{name} lacks the channel(s) {', '.join(lost)}")
        found.update({(name, k): v for k, v in channels.items()})
    width, height = meta.get("width"), meta.get("height")
    sized = isinstance(width, int) and isinstance(height, int)
    first = next(iter(found.values())).shape[:2]
    want = (height, width) if sized else first
    for (name, channel), a in found.items():
        if a.shape[:2] != want:
            raise ReferenceUnusable(path, f"{name} {channel} is {a.shape[1]}x{a.shape[0]}, "
                                          f"not the {want[1]}x{want[0]} of meta.json")
        if not np.issubdtype(a.dtype, np.number):
            raise ReferenceUnusable(path, f"{name} {channel}: {a.dtype} values")
        bad = np.isnan(a) if channel == "Z" else ~np.isfinite(a)   # background depth: inf
        if bad.any():
            raise ReferenceUnusable(path, f"{name} {channel}: {int(bad.sum())} value(s) NaN "
                                          f"or infinite")
    return found


def load_reference(path) -> ReferenceImages:
    """Read a reference folder written by :func:`make_reference`, checked.

    Raises
    ------
    ReferenceUnusable
        ``meta.json`` missing or not a mapping; a file missing, unreadable, not EXR, or
        not matching its checksum; a channel missing, of another size than
        ``width`` x ``height``, or holding NaN (or infinity, but in the depth).
    """
    path = Path(path)
    if not (path / "meta.json").is_file():
        raise ReferenceUnusable(path, "no meta.json", missing=True)
    meta = _read_meta(path)
    if meta is None:
        raise ReferenceUnusable(path, "meta.json is not a JSON mapping")
    found = _checked_channels(path, meta)
    ref = {c: a for (f, c), a in found.items() if f == "reference.exr"}
    aov = {c: a for (f, c), a in found.items() if f == "aov.exr"}
    if "RGBA" in ref and ref["RGBA"].ndim == 3 and ref["RGBA"].shape[2] == 4:
        rgb, alpha = ref["RGBA"][..., :3], ref["RGBA"][..., 3]
    elif "RGB" in ref and ref["RGB"].ndim == 3 and ref["RGB"].shape[2] == 3:
        rgb, alpha = ref["RGB"], ref.get("A", np.ones(ref["RGB"].shape[:2], np.float32))
    else:
        raise ReferenceUnusable(path, "reference.exr: its colour channel is not RGB(A)")
    err = found[("stderr.exr", "RGB")]
    if err.shape != rgb.shape:
        raise ReferenceUnusable(path, f"stderr.exr RGB has shape {err.shape}, the image "
                                      f"{rgb.shape}")

    def vec(prefix):
        return np.stack([aov[f"{prefix}.{a}"] for a in "XYZ"], -1)

    return ReferenceImages(rgb=rgb, alpha=alpha, stderr=err, depth=aov["Z"],
                           position=vec("P"), normal=vec("N"), geo_normal=vec("Ng"),
                           object_id=np.rint(aov["id"]).astype(np.int32),
                           terminator=aov["terminator"] > 0.5, meta=meta, path=path)
