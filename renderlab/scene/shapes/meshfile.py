"""The ``mesh`` shape: a triangle mesh from an OBJ, PLY, STL or glTF/GLB file, via trimesh.

Loaded with ``process=False``: trimesh keeps the file's vertices and faces as they are (no
merging, no reordering, no removal); the geometry stage does its own merging, degenerate
removal and closedness check, so a file's split vertices (per-face normals, STL's
unshared triangles) are handled once, the same way as every primitive. A glTF scene of
several meshes is concatenated with its node transforms applied. Polygons with more than
three sides are triangulated by trimesh, which does not say which triangles came from one
face; so coplanar neighbouring triangles (trimesh's ``facets``) are joined back into one
polygon, and flat shading lights a quad wall once, not as two differently lit triangles.

Files are read as bytes and checked before trimesh sees them: text that is not UTF-8 (a
Latin-1 byte in a comment or an object name) is passed on with those bytes replaced, so no
encoding has to be guessed and comments and names never matter; a file that is not of its
suffix's format (garbage, a truncated binary STL) is "not an OBJ file (...)" with the
reason. Vertices beyond ``TOL.max_magnitude`` are refused, as the scene file's numbers are.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import os
import re
from pathlib import Path

import numpy as np

from renderlab.errors import RenderlabError

__all__ = ["load_mesh", "MeshFileError", "MESH_SUFFIXES", "files_read", "confine_reads"]

#: File suffixes of the formats the scene format documents.
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".gltf", ".glb")


class MeshFileError(RenderlabError):
    """A mesh file that cannot be used: one line, ``"{where}: {detail}"``.

    Attributes
    ----------
    where : str
        The scene field (``"objects[3].shape.path"``).
    detail : str
        The rest of the line: ``'path' -> /resolved/path: what is wrong; the fix``. The
        loader reports it at the field's line and column in the scene file.
    """

    def __init__(self, where: str, detail: str):
        self.where, self.detail = where, detail
        super().__init__(f"{where}: {detail}")


#: Parsed meshes by (resolved path, modification time, size): validation reads every mesh
#: and the geometry stage then gets it again without a second parse. A few entries only.
_CACHE: dict = {}
_CACHE_SIZE = 4


def load_mesh(path, base_dir=None, where: str = "shape.path"):
    """Read a mesh file.

    Parameters
    ----------
    path : str or os.PathLike
        As written in the scene: relative paths are relative to ``base_dir``.
    base_dir : str or os.PathLike, optional
        The scene file's folder; the current directory when None.
    where : str
        The scene field, for error messages (``"objects[3].shape.path"``).

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
        As in the file (counter-clockwise is the file's convention too).
    face_polygon : (m,) int64
        One id per group of coplanar adjacent faces (see the module docstring).

    Raises
    ------
    MeshFileError
        One line naming ``where``, the resolved path and the fix: missing file or a folder,
        unsupported suffix, unreadable file, a file that is not of its suffix's format
        (garbage, truncated), a file without faces, non-finite coordinates, coordinates
        beyond ``TOL.max_magnitude`` or face indices out of range. Text in any encoding
        loads: only comments and names may hold non-ASCII bytes, and they do not matter.
    """
    try:
        resolved = Path(path).expanduser()
        if not resolved.is_absolute():
            resolved = Path(base_dir if base_dir is not None else os.getcwd()) / resolved
        resolved = resolved.resolve()
        is_file, is_dir = resolved.is_file(), resolved.is_dir()
    except (OSError, ValueError, RuntimeError) as exc:   # too long, a NUL byte, a link loop
        raise MeshFileError(where, f"{str(path)[:60]!r}: the path cannot be used "
                                   f"({getattr(exc, 'strerror', None) or exc})") from None
    head = f"{str(path)!r} -> {resolved}"
    _check_confined(where, head, resolved)
    if not is_file:
        hint = ("it is a folder, not a file" if is_dir
                else "no such file")
        raise MeshFileError(where, f"{head}: {hint}; relative paths are relative to the scene "
                                   f"file's folder ({Path(base_dir or os.getcwd()).resolve()}): "
                                   f"fix the path or put the mesh there")
    suffix = resolved.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshFileError(where, f"{head}: unsupported mesh format "
                                   f"{suffix or '(no suffix)'!r}; convert it to one of "
                                   f"{', '.join(MESH_SUFFIXES)}")
    try:
        stat = resolved.stat()
        data = resolved.read_bytes()
    except OSError as exc:
        raise MeshFileError(where, f"{head}: cannot read the file ({exc.strerror or exc})"
                            ) from None
    _note_read(resolved, data, stamp=(stat.st_mtime_ns, stat.st_size))
    key = (str(resolved), stat.st_mtime_ns, stat.st_size)
    if key not in _CACHE:
        try:
            parsed = _parse(data, suffix, resolved)
        except _Bad as exc:
            raise MeshFileError(where, f"{head}: {exc}") from None
        while len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = parsed
    return tuple(a.copy() for a in _CACHE[key])


class _Bad(Exception):
    """What is wrong with a mesh file's content (the line's end)."""


_FORMAT = {".obj": "an OBJ", ".ply": "a PLY", ".stl": "an STL", ".gltf": "a glTF",
           ".glb": "a GLB"}


def _not_format(suffix: str, reason: str) -> _Bad:
    return _Bad(f"cannot read the {suffix[1:].upper()} file: not {_FORMAT[suffix]} file "
                f"({reason}); check the file, or re-export it from the modelling tool")


def _as_utf8(data: bytes) -> bytes:
    """Text bytes as valid UTF-8: bytes that are not (a Latin-1 name or comment) become
    U+FFFD, so no text decoding downstream can fail on them."""
    try:
        data.decode("utf-8")
        return data
    except UnicodeDecodeError:
        return data.decode("utf-8", errors="replace").encode("utf-8")


#: OBJ statements too short to mean anything: a vertex with fewer than 3 coordinates, a
#: face with fewer than 3 corners (what a file cut short ends with).
_OBJ_SHORT = [
    (re.compile(rb"(?m)^[ \t]*v[ \t]+[^ \t\r\n]+(?:[ \t]+[^ \t\r\n]+)?[ \t]*\r?$"),
     "a vertex needs 3 coordinates"),
    (re.compile(rb"(?m)^[ \t]*f[ \t]+[^ \t\r\n]+(?:[ \t]+[^ \t\r\n]+)?[ \t]*\r?$"),
     "a face needs at least 3 corners"),
]


def _prepare(data: bytes, suffix: str) -> bytes:
    """The file's bytes as trimesh may read them; raise _Bad for what is not the format."""
    if suffix == ".obj":
        if b"\0" in data:
            raise _not_format(suffix, "it holds binary data, NUL bytes, and OBJ is text")
        for rx, what in _OBJ_SHORT:
            m = rx.search(data)
            if m:
                line = data.count(b"\n", 0, m.start()) + 1
                shown = m.group(0).strip().decode("utf-8", "replace")[:40]
                raise _Bad(f"cannot read the OBJ file: line {line}, {shown!r}, {what} (a "
                           f"truncated file?); repair or re-export it")
        return _as_utf8(data)
    if suffix == ".stl":
        if len(data) >= 84:
            count = int(np.frombuffer(data, "<u4", 1, 80)[0])
            if 84 + 50 * count == len(data):
                return data                                   # binary STL
        if data.lstrip()[:5].lower() == b"solid" and b"\0" not in data:
            return _as_utf8(data)                             # ASCII STL
        if len(data) < 84:
            raise _not_format(suffix, f"{len(data)} bytes, shorter than binary STL's 84-byte "
                                      f"header, and not ASCII STL, which starts with 'solid'")
        raise _not_format(suffix, f"as binary STL its header announces {count} triangles, "
                                  f"{84 + 50 * count} bytes, but the file has {len(data)} "
                                  f"(truncated?); and it is not ASCII STL, which starts with "
                                  f"'solid'")
    if suffix == ".ply":
        if not data.startswith(b"ply"):
            raise _not_format(suffix, "it does not start with 'ply'")
        end = data.find(b"end_header")
        header = data[:end if end >= 0 else len(data)]
        if any(b > 127 for b in header):                      # a comment's Latin-1 bytes
            data = bytes(b if b < 128 else 63 for b in header) + data[len(header):]
        return data
    if suffix == ".gltf":
        if not data.lstrip()[:1] == b"{":
            raise _not_format(suffix, "glTF is JSON text, starting with '{'")
        return _as_utf8(data)
    if not data.startswith(b"glTF"):
        raise _not_format(suffix, "it does not start with 'glTF'")
    return data


def _parse(data: bytes, suffix: str, resolved: Path):
    """(vertices, faces, face_polygon) of a mesh file's bytes; raise _Bad."""
    import io
    import warnings

    import trimesh  # heavy import, only when a scene has a mesh

    from renderlab.tolerances import TOL

    fmt = suffix[1:].upper()
    if not data.strip():
        raise _Bad("the file has no triangles (points or lines only, or empty); export the "
                   "surface as faces")
    data = _prepare(data, suffix)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")               # trimesh's own RuntimeWarnings
        try:
            mesh = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh",
                                process=False,
                                resolver=_recording_resolver(trimesh, resolved))
        except IndexError as exc:
            detail = _content_free(exc, data)
            raise _Bad(f"face indices out of range ({detail}); repair the file") from None
        except ImportError:
            raise _Bad(f"cannot read the {fmt} file: it holds text that is not UTF-8, whose "
                       f"encoding trimesh would have to guess; re-export it as UTF-8") from None
        except Exception as exc:  # trimesh raises many kinds for corrupt files
            detail = _content_free(exc, data)
            if suffix == ".obj" and "unmatched data" in detail:     # numpy's number parser
                detail = "a 'v' or 'f' line holds something that is not a number"
            raise _Bad(f"cannot read the {fmt} file ({detail}); re-export it from the "
                       f"modelling tool") from None
    faces = getattr(mesh, "faces", None)
    vertices = getattr(mesh, "vertices", None)
    if faces is None or vertices is None or len(faces) == 0:
        if suffix == ".obj" and not re.search(rb"(?m)^[ \t]*[vf][ \t]", data):
            raise _not_format(suffix, "no vertex ('v') or face ('f') lines")
        raise _Bad("the file has no triangles (points or lines only, or empty); export the "
                   "surface as faces")
    vertices = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.array(faces, dtype=np.int64).reshape(-1, 3)
    if not np.isfinite(vertices).all():
        raise _Bad(f"{int((~np.isfinite(vertices).all(1)).sum())} vertices have NaN or "
                   f"infinite coordinates; repair the file")
    big = np.abs(vertices).max(axis=1) > TOL.max_magnitude
    if big.any():
        limit = f"{TOL.max_magnitude:.0e}".replace("e+", "e")
        raise _Bad(f"{int(big.sum())} vertices have coordinates beyond +-{limit} (largest "
                   f"{np.abs(vertices).max():.3g}), where products of coordinates overflow "
                   f"the renderer's arithmetic: rescale the model in the file")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise _Bad(f"face indices out of range (the file has {len(vertices)} vertices); "
                   f"repair the file")
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        polygons = _facet_polygons(trimesh, vertices, faces)
    return vertices, faces, polygons


def _facet_polygons(trimesh, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) int64 polygon id per face: one id per group of coplanar adjacent faces."""
    merged = trimesh.Trimesh(vertices, faces, process=False)
    merged.merge_vertices()
    polygon = np.full(len(faces), -1, np.int64)
    for k, group in enumerate(merged.facets):
        polygon[group] = k
    lone = polygon < 0
    polygon[lone] = len(merged.facets) + np.arange(int(lone.sum()))
    # renumber densely in face order, as every builder does
    _, dense = np.unique(polygon, return_inverse=True)
    return dense.astype(np.int64)


# --------------------------------------------------------------------------- files read
# Every mesh file read, and every file trimesh reads for it (an OBJ's mtllib, a glTF's
# buffers: trimesh keeps those below the mesh's folder), with the SHA-256 of the bytes
# read, for run.json's ``files_read``; and the folders a session may read from.
_READS: dict = {}           # resolved mesh path -> [{"path", "sha256", "bytes"}, ...]
_READS_SIZE = 64
_STAMPS: dict = {}          # resolved mesh path -> (mtime_ns, size) when noted
_ROOTS: contextvars.ContextVar = contextvars.ContextVar("renderlab_mesh_roots", default=None)


def _note_read(resolved: Path, data: bytes, side_of: Path | None = None, stamp=None) -> None:
    if side_of is None:
        known = _READS.get(str(resolved))
        if stamp is not None and known and _STAMPS.get(str(resolved)) == stamp:
            return                      # the same file again (validation, then geometry)
        entry = {"path": str(resolved), "sha256": hashlib.sha256(data).hexdigest(),
                 "bytes": len(data)}
        _READS.pop(str(resolved), None)
        while len(_READS) >= _READS_SIZE:
            _STAMPS.pop(next(iter(_READS)), None)
            _READS.pop(next(iter(_READS)))
        _READS[str(resolved)] = [entry]
        _STAMPS[str(resolved)] = stamp
    else:
        entry = {"path": str(resolved), "sha256": hashlib.sha256(data).hexdigest(),
                 "bytes": len(data)}
        reads = _READS.setdefault(str(side_of), [])
        if entry not in reads:
            reads.append(entry)


def files_read(path, base_dir=None) -> list:
    """What reading the mesh at ``path`` (as in the scene) read: its file first, then the
    files it refers to, each ``{"path", "sha256", "bytes"}``; [] if it was not read."""
    resolved = Path(path).expanduser()
    if not resolved.is_absolute():
        resolved = Path(base_dir if base_dir is not None else os.getcwd()) / resolved
    return [dict(e) for e in _READS.get(str(resolved.resolve()), [])]


@contextlib.contextmanager
def confine_reads(roots):
    """Within the block, mesh files are read only from below ``roots`` (resolved: a
    symlink pointing out is outside), for a session serving others (a lab page, a server);
    the command line reads the user's own files wherever they are."""
    token = _ROOTS.set(tuple(Path(r).resolve() for r in roots))
    try:
        yield
    finally:
        _ROOTS.reset(token)


def _check_confined(where: str, head: str, resolved: Path) -> None:
    roots = _ROOTS.get()
    if roots is not None and not any(resolved.is_relative_to(r) for r in roots):
        raise MeshFileError(where, f"{head}: outside the folders this session may read "
                                   f"({', '.join(map(str, roots))}); put the mesh below one")


def _recording_resolver(trimesh, resolved: Path):
    """trimesh's file resolver for ``resolved``'s folder, noting each file it reads."""
    base = trimesh.resolvers.FilePathResolver

    class Recording(base):
        def get(self, name):
            data = super().get(name)
            names = (name.strip(), name.strip().lstrip("/"), os.path.split(name)[-1])
            for candidate in names:             # base.get's order
                try:
                    found = self.absolute(candidate)
                except ValueError:
                    continue
                if found.exists():                     # the one base.get read
                    _note_read(found, data, side_of=resolved)
                    break
            return data

        def namespaced(self, namespace):
            return Recording(os.path.join(self.parent, namespace))

    return Recording(str(resolved))


def _content_free(exc: BaseException, data: bytes) -> str:
    """An exception's message for an error line, with none of the file's content in it:
    quoted parts, and words of three or more characters that occur in the file's bytes as
    whole words, become '...' (parsers quote what they could not read: a password file
    named x.ply must not be printed). Only the message's own words remain."""
    text = " ".join(str(exc).split())
    text = re.sub(r"b?'[^']*'|b?\"[^\"]*\"", "'...'", text)

    def scrub(m):
        word = m.group(0)
        if len(word) < 3:
            return word
        token = rb"(?<![\w.-])" + re.escape(word.encode("utf-8", "replace")) + rb"(?![\w.-])"
        return "..." if re.search(token, data) else word

    text = re.sub(r"[^\s,;:()\[\]{}=<>'\"]+", scrub, text)
    return text or type(exc).__name__
