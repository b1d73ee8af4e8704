"""A render job as a batch, a sweep and the report name it, and how its ``job.json`` writes
its overrides.

A :class:`Job` is (scene file, overrides, point id, output folder). ``renderlab batch``
runs jobs (:mod:`renderlab.batch.jobs`) and leaves ``job.json`` in each job's folder; the
report reads those folders back into jobs without running anything, so the job's shape
lives here, below both.

``job.json``'s ``files`` lists each file the job made as ``{"path", "bytes", "sha256"}``
(:func:`file_entry`, the path relative to the job's folder); a job is done only when
every file it must make is listed and each listed file is there with its size and hash
(:func:`files_intact`). A record of any other shape (not JSON, not a mapping, ``files``
not a list of such entries, empty) means "not done", never an error.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Job", "JOB_FILE", "override_text", "override_from_text", "file_entry",
           "read_job_record", "files_intact", "file_sha256"]

#: The record a finished job leaves in its folder, written last.
JOB_FILE = "job.json"


@dataclass(frozen=True)
class Job:
    """One render + reference + compare.

    Attributes
    ----------
    scene : str
        The scene file.
    overrides : tuple
        ``(path, value)`` pairs or ``path=value`` strings, for ``load_scene``.
    point_id : str or None
        The sweep point's id; None for a plain scene.
    out : str
        The job's folder.
    label : str
        How messages name it: the file, and ``[point-id]`` for a sweep point.
    error : str or None
        Set when the scene could not even be expanded (the job fails with it).
    """

    scene: str
    overrides: tuple = ()
    point_id: str | None = None
    out: str = ""
    label: str = ""
    error: str | None = field(default=None, compare=False)


def override_text(overrides) -> list[str]:
    """``job.json``'s overrides: ``path=value`` strings as given, ``(path, value)`` pairs
    as JSON ``[path, value]`` (a value of any type survives the round trip)."""
    return [o if isinstance(o, str) else json.dumps(list(o), sort_keys=True, default=str)
            for o in overrides]


def override_from_text(text: str):
    """One of :func:`override_text`'s strings back to what ``load_scene`` takes."""
    if text.startswith("["):
        try:
            pair = json.loads(text)
            if isinstance(pair, list) and len(pair) == 2 and isinstance(pair[0], str):
                return tuple(pair)
        except ValueError:
            pass
    return text


def file_sha256(path) -> str:
    """sha256 hex digest of a file's bytes, read in 1 MB pieces."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_entry(folder, name: str) -> dict:
    """``{"path": name, "bytes", "sha256"}`` of the file ``folder/name`` as it is now."""
    path = Path(folder) / name
    return {"path": name, "bytes": path.stat().st_size, "sha256": file_sha256(path)}


def read_job_record(folder) -> dict | None:
    """``folder/job.json`` as a mapping; None when missing, unreadable, not JSON or not a
    mapping."""
    try:
        record = json.loads((Path(folder) / JOB_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def files_intact(folder, files, required=()) -> bool:
    """True when ``files`` (a record's ``files``) is a non-empty list of
    :func:`file_entry` mappings naming every path of ``required``, each a file inside
    ``folder`` with the size and sha256 recorded.

    Parameters
    ----------
    folder : str or Path
        The job's folder.
    files : object
        What the record holds (any shape: anything but such a list is False).
    required : iterable of str
        Paths the job always makes (``run.json``, the comparison's files).
    """
    if not isinstance(files, list) or not files:
        return False
    folder = Path(folder)
    listed = set()
    for entry in files:
        if not (isinstance(entry, dict) and isinstance(entry.get("path"), str)
                and isinstance(entry.get("sha256"), str)
                and type(entry.get("bytes")) is int):
            return False
        rel = Path(entry["path"])
        if rel.is_absolute() or ".." in rel.parts or not rel.parts:
            return False
        path = folder / rel
        try:
            if not path.is_file() or path.stat().st_size != entry["bytes"]:
                return False
            if file_sha256(path) != entry["sha256"]:
                return False
        except OSError:
            return False
        listed.add(rel.as_posix())
    return set(required) <= listed
