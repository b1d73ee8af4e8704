"""Which files the lab page may read and serve: the scene folders it was given, nothing else.

A scene is named on the page by an id, ``<root>/<path inside the root>`` with ``/``
separators (``configs/spheres-shading.yaml``), where ``<root>`` is the folder's name as
given on the command line (made unique: ``configs``, ``configs-2``). :meth:`SceneRoots.resolve`
turns an id back into a file, refusing ids that are absolute, that climb out (``..``), or
whose resolved file lies outside the folder (a symlink pointing out): :class:`LabPathError`
with an HTTP status (403 refused, 404 unknown). The output folder's files are served by
:func:`confined_file` under the same rules.

Which scenes a folder lists: its own scene files (``*.yaml``, ``*.yml``), not those of its
sub-folders, the rule ``renderlab batch`` and ``renderlab report`` follow. So ``renderlab
lab configs/`` lists the examples and leaves out ``configs/bench/`` (the benchmarks' scenes,
a 1M-triangle sphere among them, far too slow for a page that renders on each change) and
``configs/experiments/``; a sub-folder is served when it is given itself (``renderlab lab
configs/ configs/experiments/``, its ids then ``experiments/...``). A scene of an unlisted
sub-folder is not served either (404). Mesh files may still be read from anywhere inside
a given folder (``configs/meshes/house.obj``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from renderlab.errors import RenderlabError

__all__ = ["LabPathError", "SceneRoots", "Root", "confined_file", "SCENE_SUFFIXES"]

#: What the lab lists and serves as a scene: YAML scene files.
SCENE_SUFFIXES = (".yaml", ".yml")
_DRIVE = re.compile(r"^[A-Za-z]:")


class LabPathError(RenderlabError):
    """A path the lab refuses or does not know; ``status`` is the HTTP status (403, 404)."""

    def __init__(self, status: int, message: str):
        self.status = status
        super().__init__(message)


def _parts(text: str, what: str) -> tuple:
    """The components of a relative ``/``-separated path, or LabPathError (403 / 400)."""
    if not isinstance(text, str) or not text or "\x00" in text:
        raise LabPathError(400, f"{what}: expected a path such as configs/spheres-shading.yaml")
    if text.startswith(("/", "\\")) or _DRIVE.match(text) or "\\" in text:
        raise LabPathError(403, f"{what} {text!r}: absolute paths are refused; name a file "
                                f"inside the folders this lab serves")
    parts = PurePosixPath(text).parts
    if ".." in parts:
        raise LabPathError(403, f"{what} {text!r}: paths that climb out ('..') are refused")
    return tuple(p for p in parts if p != ".")


def _inside(path: Path, root: Path) -> Path:
    """``path`` resolved; LabPathError 403 when that leaves ``root`` (resolved)."""
    try:
        resolved = path.resolve()
    except (OSError, RuntimeError, ValueError) as exc:      # a link loop, a name too long
        raise LabPathError(403, f"{path.name!r}: the path cannot be used ({exc})") from None
    if not resolved.is_relative_to(root):
        raise LabPathError(403, f"{path.name!r}: leaves the folder it is served from "
                                f"(a symlink pointing out); refused")
    return resolved


@dataclass(frozen=True)
class Root:
    """A folder the lab serves scenes from (or one scene file's folder, serving that file).

    Attributes
    ----------
    name : str
        The id prefix.
    folder : Path
        Resolved.
    only : Path or None
        For a single scene file given on the command line: the one file served.
    shown : Path
        The folder as given (relative to the working folder when it was), for error lines.
    """

    name: str
    folder: Path
    only: Path | None
    shown: Path


class SceneRoots:
    """The scene folders (and single scene files) given to the lab.

    Parameters
    ----------
    targets : sequence of str or Path
        Folders (their own scene files, not their sub-folders') and scene files; each
        must exist.
    """

    def __init__(self, targets):
        self.roots: dict[str, Root] = {}
        for t in targets:
            given = Path(t)
            if not given.exists():
                raise RenderlabError(f"{given}: no such scene file or folder")
            only = given.resolve() if given.is_file() else None
            folder = (given.parent if only is not None else given)
            name = (folder.resolve().name or "scenes") if only is None else only.parent.name
            name = name or "scenes"
            base, k = name, 2
            while name in self.roots:
                name, k = f"{base}-{k}", k + 1
            self.roots[name] = Root(name, folder.resolve(), only, folder)

    @property
    def folders(self) -> list[Path]:
        """Every served folder, resolved: the places mesh files may be read from."""
        return [r.folder for r in self.roots.values()]

    def scenes(self) -> list[str]:
        """The ids of every scene file served, sorted per root: each folder's own scene
        files (not its sub-folders'); symlinks pointing out of their folder are left out."""
        out = []
        for root in self.roots.values():
            files = [root.only] if root.only is not None else sorted(
                p for p in root.folder.iterdir() if p.suffix.lower() in SCENE_SUFFIXES)
            for p in files:
                try:
                    resolved = _inside(p, root.folder)
                except LabPathError:
                    continue
                if resolved.is_file():
                    out.append(f"{root.name}/{p.relative_to(root.folder).as_posix()}")
        return out

    def resolve(self, scene_id: str) -> Path:
        """The scene file of ``scene_id``, as a path to hand to ``load_scene`` (relative to
        the working folder when the root was given so, so error lines read like the CLI's).

        Raises
        ------
        LabPathError
            403 for an absolute path, ``..``, or a file resolving outside its folder;
            404 for an unknown root, a missing file, or one in a sub-folder (not served
            unless given itself).
        """
        parts = _parts(scene_id, "scene")
        if len(parts) < 2 or parts[0] not in self.roots:
            raise LabPathError(404, f"scene {scene_id!r}: not one this lab serves; its "
                                    f"folders are {', '.join(self.roots)}")
        root = self.roots[parts[0]]
        rel = Path(*parts[1:])
        resolved = _inside(root.folder / rel, root.folder)
        if root.only is not None and resolved != root.only:
            raise LabPathError(404, f"scene {scene_id!r}: this lab serves only "
                                    f"{root.name}/{root.only.name} from that folder")
        if not resolved.is_file() or resolved.suffix.lower() not in SCENE_SUFFIXES:
            raise LabPathError(404, f"scene {scene_id!r}: no such scene file")
        if len(parts) > 2:
            raise LabPathError(404, f"scene {scene_id!r}: in a sub-folder of "
                                    f"{root.shown}; the lab serves a folder's own scene "
                                    f"files only (give the sub-folder itself to serve it)")
        return root.shown / rel


def confined_file(folder: Path, rel: str) -> Path:
    """The file ``rel`` (``/``-separated) inside ``folder``; LabPathError 403 / 404."""
    parts = _parts(rel, "file")
    folder = Path(folder).resolve()
    resolved = _inside(folder.joinpath(*parts), folder)
    if not resolved.is_file():
        raise LabPathError(404, f"file {rel!r}: not found")
    return resolved

