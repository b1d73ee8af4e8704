"""Reusing the geometry build of an unchanged object: in this process, and on disk.

The geometry stage (``scene/build.py``) builds each scene object into a world-space
:class:`~renderlab.scene.build.ObjectMesh`. That build depends only on

* the object's resolved config (shape, transform, ``smooth``, ``normal_weighting``, its
  name and index, which the build's warnings quote; not ``shading`` nor ``material``,
  which are applied when the objects are concatenated),
* the content of its mesh file (the sha256 of every byte read: the file and the files it
  refers to, an OBJ's .mtl or a glTF's buffers, ``meshfile.files_read``),
* whether vertex normals were asked for (``vertex_normals``, see ``plan.py``), and
* the build code: the sources of ``renderlab/scene`` (build, normals, transform, shapes)
  and ``tolerances.py``, renderlab's, numpy's and numba's versions.

Those are hashed into a key (:func:`object_key`). Two caches answer for it:

* **memory**: a least-recently-used table of built meshes, at most
  :data:`MEMORY_CACHE_BYTES` of arrays (sweeps, the Python API rendering the same scene
  again). A hit returns the cached arrays themselves, not copies: a built Geometry's arrays
  must not be modified in place (nothing in renderlab does).
* **disk**: one ``<key>.geom`` per object (raw arrays behind a JSON header, see
  :data:`_MAGIC`) in ``$RENDERLAB_GEOMETRY_CACHE_DIR``, else
  ``$RENDERLAB_CACHE_DIR/geometry``, else ``~/.cache/renderlab/geometry``; written
  atomically (temporary file, then rename), only for mesh files and for primitives of at least
  :data:`DISK_MIN_FACES` faces (smaller ones build faster than they load), at most
  :data:`DISK_CACHE_BYTES` in all (oldest files removed first). The header holds the
  sha256 of each array's bytes, checked on every load, with the arrays' shapes, index
  ranges and finite coordinates. A file that cannot be read, is truncated or corrupt, whose
  bytes differ from their checksum, or holds another key, inconsistent arrays or a NaN is
  dropped, rebuilt and written again, and the build's warnings say so once
  (:func:`take_rejection`): the cache never stops a render and never changes an image.
  Checking reads every byte (sha256, about 0.5-1 GB/s): a 330k-face sphere's 37 MB take
  about 0.1 s to load, a sixth of its build on a loaded 2-core machine. Setting the
  directory variable to ``off`` disables the disk cache.

:data:`STATS` counts hits and misses (the tests read it); :func:`clear_memory` empties
the in-process table.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np

__all__ = ["object_key", "lookup", "store", "wait", "clear_memory", "cache_dir", "STATS",
           "take_rejection", "MEMORY_CACHE_BYTES", "DISK_MIN_FACES", "DISK_CACHE_BYTES"]

#: Arrays kept in memory at most: eight 1M-triangle smooth meshes (about 120 MB each).
MEMORY_CACHE_BYTES = 1 << 30
#: Primitives are written to disk from this many faces on. Below it a build costs under
#: about 10 ms (a 50k-face UV sphere: 9 ms to build, 1 ms from a page-cached file; 200k:
#: 39 ms and 2.5 ms), too little to be worth a file per object: sweeps and fuzzing would
#: fill the folder with small files. Mesh files are written at any size (one file per
#: mesh a user keeps; the loader still parses the file to validate the scene, the cache
#: saves the merging, closedness and normals of the geometry stage).
DISK_MIN_FACES = 50_000
#: The disk cache's size cap: the oldest files (by last use) go first beyond it.
DISK_CACHE_BYTES = 2 << 30
#: Files not used for this long (seconds) are removed: every change of the build code
#: gives new keys, and the files of the old ones would otherwise wait for the size cap.
DISK_MAX_AGE = 30 * 24 * 3600
#: Write cache files in a background thread (a 1M-triangle mesh is about 100 MB), so the
#: first render does not wait for the disk; :func:`wait` joins them.
BACKGROUND_WRITES = True
_PENDING: list = []
_LOCK = threading.Lock()

#: Hits and misses since the process started (``memory_hits``, ``disk_hits``, ``misses``,
#: ``disk_writes``, ``disk_rejected``: files ignored as unreadable, stale or corrupt).
STATS = {"memory_hits": 0, "disk_hits": 0, "misses": 0, "disk_writes": 0, "disk_rejected": 0}

_ARRAYS = ("vertices", "normals", "faces", "face_normals", "face_polygon", "polygon_normals",
           "polygon_centroids")
_MEMORY: OrderedDict = OrderedDict()       # key -> (ObjectMesh, warnings, nbytes)
_MEMORY_BYTES = [0]
_REJECTED: dict = {}                      # key -> why its disk file was dropped
_CODE_VERSION: list = []
_ENV = ("RENDERLAB_GEOMETRY_CACHE_DIR", "RENDERLAB_CACHE_DIR")


def _code_version() -> str:
    """A digest of the build code and the libraries whose arithmetic it uses (once)."""
    if not _CODE_VERSION:
        import numba

        import renderlab

        root = Path(renderlab.__file__).parent
        h = hashlib.sha256(f"{renderlab.__version__}|{np.__version__}|{numba.__version__}"
                           .encode())
        files = sorted((root / "scene").glob("*.py")) + sorted(
            (root / "scene" / "shapes").glob("*.py")) + [root / "tolerances.py"]
        for f in files:
            h.update(f.name.encode())
            try:
                h.update(f.read_bytes())
            except OSError:
                h.update(b"?")
        _CODE_VERSION.append(h.hexdigest())
    return _CODE_VERSION[0]


def _mesh_files(obj, index: int, base_dir) -> list | None:
    """[{"path", "sha256", "bytes"}, ...] read for a mesh object; None for primitives.

    Reads the file through ``load_mesh`` (whose parse is cached by path, time and size),
    so the hash is of the content the build will use."""
    if getattr(obj.shape, "type", None) != "mesh":
        return None
    from renderlab.scene.shapes.meshfile import files_read, load_mesh

    load_mesh(obj.shape.path, base_dir,            # raises what the build would raise
              where=f"objects[{index}].shape.path")
    return [{"sha256": e["sha256"], "bytes": e["bytes"]}
            for e in files_read(obj.shape.path, base_dir)]


def object_key(obj, index: int, base_dir, vertex_normals: bool) -> tuple[str, bool]:
    """The cache key of one object's build, and whether it is a mesh file.

    Parameters
    ----------
    obj : renderlab.config.schema.SceneObject
    index : int
        Its position in ``Scene.objects`` (the warnings name it).
    base_dir : str, os.PathLike or None
        The folder mesh paths are relative to.
    vertex_normals : bool
        Smooth objects get vertex normals (False: zeros, see ``build_object``); no part
        of a faceted object's key.

    Returns
    -------
    key : str
        sha256 hex digest.
    is_mesh : bool
    """
    config = obj.model_dump(mode="json")
    config.pop("shading", None)
    config.pop("material", None)
    files = _mesh_files(obj, index, None if base_dir is None else Path(base_dir))
    if files is not None:
        config["shape"].pop("path", None)        # the content decides, not where it lies
    text = json.dumps({"object": config, "index": index, "files": files,
                       "vertex_normals": bool(vertex_normals) or not obj.smooth,
                       "code": _code_version()},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest(), files is not None


# --------------------------------------------------------------------------- memory
def clear_memory() -> None:
    """Forget every mesh held in this process."""
    with _LOCK:
        _MEMORY.clear()
        _MEMORY_BYTES[0] = 0


def _nbytes(mesh) -> int:
    return int(sum(getattr(mesh, a).nbytes for a in _ARRAYS))


def _remember(key: str, mesh, warnings: list) -> None:
    n = _nbytes(mesh)
    if n > MEMORY_CACHE_BYTES:
        return
    for a in _ARRAYS:      # shared by every later render: an in-place write would leak
        getattr(mesh, a).flags.writeable = False
    with _LOCK:                          # batch jobs may build in several threads
        if key in _MEMORY:
            _MEMORY_BYTES[0] -= _MEMORY.pop(key)[2]
        while _MEMORY and _MEMORY_BYTES[0] + n > MEMORY_CACHE_BYTES:
            _MEMORY_BYTES[0] -= _MEMORY.popitem(last=False)[1][2]
        _MEMORY[key] = (mesh, list(warnings), n)
        _MEMORY_BYTES[0] += n


# --------------------------------------------------------------------------- disk
def cache_dir() -> Path | None:
    """The disk cache's folder, or None when disabled (``...=off``)."""
    for name in _ENV:
        value = os.environ.get(name)
        if value:
            if value.strip().lower() == "off":
                return None
            return Path(value) / "geometry" if name == "RENDERLAB_CACHE_DIR" else Path(value)
    return Path.home() / ".cache" / "renderlab" / "geometry"


#: The disk format: this magic line, the header's length (8 bytes, little-endian), the
#: header (JSON: key, closed, degenerate, warnings, each array's name, dtype, shape and
#: offset, and ``sha256``: each array's digest), then the arrays' raw bytes at 64-byte
#: aligned offsets, read by mapping the file copy-on-write (no archive layer, no copy).
_MAGIC = b"renderlab-geometry 3\n"        # 3: array checksums; 2: int32 indices
_ALIGN = 64
SUFFIX = ".geom"


def _digest(a: np.ndarray) -> str:
    return hashlib.sha256(memoryview(np.ascontiguousarray(a)).cast("B")
                          if a.nbytes else b"").hexdigest()


def _usable(mesh) -> bool:
    """Every coordinate finite and within the build's world limit (what a build of a valid
    scene gives; a cached file must hold no less)."""
    from renderlab.scene.build import _WORLD_LIMIT

    for a in _ARRAYS:
        x = getattr(mesh, a)
        if x.dtype.kind == "f" and x.size and not (np.isfinite(x).all()
                                                   and np.abs(x).max() <= _WORLD_LIMIT):
            return False
    return True


def _read_disk(path: Path, key: str):
    """(ObjectMesh, warnings) from a cache file, or None when missing, unreadable,
    truncated, corrupt, of another key, inconsistent or not finite (then the reason is
    kept for :func:`take_rejection`)."""
    from renderlab.scene.build import ObjectMesh

    try:
        f = open(path, "rb")
    except FileNotFoundError:
        return None
    except OSError as exc:
        _reject(path, key, f"cannot be read ({exc.strerror or exc})")
        return None
    try:
        with f:
            size = os.fstat(f.fileno()).st_size
            if f.read(len(_MAGIC)) != _MAGIC:
                raise ValueError("not a geometry cache file")
            n = int.from_bytes(f.read(8), "little")
            if not 0 < n < min(size, 1 << 20):
                raise ValueError("header length")
            head = json.loads(f.read(n).decode())
            if not isinstance(head, dict) or head.get("key") != key:
                raise ValueError("holds another key")
            sums = head.get("sha256")
            if not isinstance(sums, dict):
                raise ValueError("no checksums")
            arrays = {}
            # mapped copy-on-write: pages load as the render touches them, no copy made
            # (the file is only ever replaced by a rename, never rewritten in place)
            mapped = np.memmap(path, np.uint8, mode="c")
            for name, dtype, shape, offset in head["arrays"]:
                dtype, shape = np.dtype(dtype), tuple(int(x) for x in shape)
                nbytes = int(np.prod(shape)) * dtype.itemsize
                if offset % _ALIGN or offset + nbytes > size:
                    raise ValueError("truncated")
                if name in _ARRAYS and _digest(mapped[offset:offset + nbytes]) != sums.get(name):
                    raise ValueError(f"the bytes of {name} differ from their checksum")
                arrays[name] = (mapped[offset:offset + nbytes].view(np.ndarray).view(dtype)
                                .reshape(shape))
            arrays = {a: arrays[a] for a in _ARRAYS}
            closed, degenerate = bool(head["closed"]), int(head["degenerate"])
            warnings = head["warnings"]
        nv, nf, npoly = (len(arrays["vertices"]), len(arrays["faces"]),
                         len(arrays["polygon_normals"]))
        shapes = {"vertices": (nv, 3), "normals": (nv, 3), "faces": (nf, 3),
                  "face_normals": (nf, 3), "face_polygon": (nf,),
                  "polygon_normals": (npoly, 3), "polygon_centroids": (npoly, 3)}
        for a, shape in shapes.items():
            want = np.int32 if a in ("faces", "face_polygon") else np.float64
            if arrays[a].shape != shape or arrays[a].dtype != want:
                raise ValueError(f"{a}: {arrays[a].shape} {arrays[a].dtype}")
        if nf and not (0 <= arrays["faces"].min() and arrays["faces"].max() < nv
                       and 0 <= arrays["face_polygon"].min()
                       and arrays["face_polygon"].max() < npoly):
            raise ValueError("indices out of range")
        if not isinstance(warnings, list) or not all(isinstance(w, str) for w in warnings):
            raise ValueError("warnings")
        mesh = ObjectMesh(**arrays, closed=closed, degenerate=degenerate)
        if not _usable(mesh):
            raise ValueError("NaN, infinite or out-of-range coordinates")
    except Exception as exc:  # noqa: BLE001 - any unreadable file is a miss, never an error
        _reject(path, key, str(exc) if type(exc) is ValueError else "has a corrupt header")
        return None
    try:
        os.utime(path)                            # last use, for the size cap
    except OSError:
        pass
    return mesh, warnings


def _reject(path: Path, key: str, reason: str) -> None:
    """Count a dropped file and keep why for :func:`take_rejection` (the rebuild then
    overwrites it)."""
    with _LOCK:
        STATS["disk_rejected"] += 1
        _REJECTED[key] = f"{path} {reason}"


def take_rejection(key: str) -> str | None:
    """Why the disk file of ``key`` was dropped by the last :func:`lookup` (once: the
    reason is forgotten as it is returned), or None."""
    with _LOCK:
        return _REJECTED.pop(key, None)


def _write_disk(folder: Path, key: str, mesh, warnings: list) -> None:
    """Write atomically: a temporary file in ``folder``, renamed onto ``<key>.geom`` only
    when complete (``io/atomic.py``'s rule; not imported: ``scene`` sits below ``io``)."""
    import tempfile

    if not _usable(mesh):          # a load would reject it: not worth the disk
        return
    arrays = [(a, np.ascontiguousarray(getattr(mesh, a))) for a in _ARRAYS]
    specs, offset = [], 0
    for name, a in arrays:
        specs.append([name, a.dtype.str, list(a.shape), offset])
        offset += -(-a.nbytes // _ALIGN) * _ALIGN
    head = {"key": key, "closed": bool(mesh.closed), "degenerate": int(mesh.degenerate),
            "warnings": list(warnings), "arrays": specs,
            "sha256": {name: _digest(a) for name, a in arrays}}
    # the header's size depends on the offsets, which depend on it: grow until it fits
    base = len(_MAGIC) + 8
    relative = [spec[3] for spec in specs]
    start = -(-(base + len(json.dumps(head))) // _ALIGN) * _ALIGN
    while True:
        for spec, r in zip(specs, relative):
            spec[3] = start + r
        text = json.dumps(head).encode()
        if base + len(text) <= start:
            break
        start += _ALIGN
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key[:16]}.", suffix=".tmp", dir=folder)
        with os.fdopen(fd, "wb") as f:
            f.write(_MAGIC + len(text).to_bytes(8, "little") + text)
            for (name, a), spec in zip(arrays, specs):
                f.seek(spec[3])
                f.write(memoryview(a).cast("B") if a.nbytes else b"")
        os.replace(tmp, folder / f"{key}{SUFFIX}")
        tmp = None
        with _LOCK:
            STATS["disk_writes"] += 1
            _trim(folder)
    except OSError:
        pass                                      # a read-only or full disk: no cache
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _trim(folder: Path) -> None:
    """Remove the oldest files beyond :data:`DISK_CACHE_BYTES`, those unused for
    :data:`DISK_MAX_AGE`, and temporaries a killed process left (older than an hour)."""
    import time

    for p in folder.glob(".*.tmp"):
        try:
            if time.time() - p.stat().st_mtime > 3600:
                p.unlink()
        except OSError:
            pass
    files = []
    for p in folder.glob(f"*{SUFFIX}"):
        try:
            st = p.stat()
            if time.time() - st.st_mtime > DISK_MAX_AGE:
                p.unlink()          # unused for a month: built by older code, most likely
                continue
        except OSError:
            continue
        files.append((st.st_mtime, st.st_size, p))
    total = sum(f[1] for f in files)
    for _, size, p in sorted(files, key=lambda f: f[0]):
        if total <= DISK_CACHE_BYTES:
            break
        try:
            p.unlink()
            total -= size
        except OSError:
            pass


# --------------------------------------------------------------------------- public
def lookup(key: str):
    """(ObjectMesh, warnings, source) for a cached build, or None; ``source`` is
    ``"memory"`` or ``"disk"`` (a disk hit is also kept in memory)."""
    with _LOCK:
        hit = _MEMORY.get(key)
        if hit is not None:
            _MEMORY.move_to_end(key)
            STATS["memory_hits"] += 1
    if hit is not None:
        return hit[0], list(hit[1]), "memory"
    folder = cache_dir()
    if folder is not None:
        found = _read_disk(folder / f"{key}{SUFFIX}", key)
        if found is not None:
            STATS["disk_hits"] += 1
            _remember(key, *found)
            return found[0], list(found[1]), "disk"
    STATS["misses"] += 1
    return None


def store(key: str, mesh, warnings: list, is_mesh: bool) -> bool:
    """Keep a fresh build in memory and, for mesh files and large primitives, on disk.

    Returns
    -------
    bool
        Written to disk.
    """
    _remember(key, mesh, warnings)
    folder = cache_dir()
    if folder is None or not (is_mesh or len(mesh.faces) >= DISK_MIN_FACES):
        return False
    if not BACKGROUND_WRITES:
        before = STATS["disk_writes"]
        _write_disk(folder, key, mesh, warnings)
        return STATS["disk_writes"] > before
    # the arrays are never modified once built, so the render goes on while they are
    # written; not a daemon thread: the interpreter finishes the write before it exits
    thread = threading.Thread(target=_write_disk, args=(folder, key, mesh, list(warnings)),
                              name=f"renderlab-geometry-cache-{key[:8]}")
    _PENDING.append(thread)
    thread.start()
    return True


def wait() -> None:
    """Wait until every disk write started by :func:`store` has finished."""
    while _PENDING:
        _PENDING.pop().join()
