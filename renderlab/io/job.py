"""A render job as a batch, a sweep and the report name it, and how its ``job.json`` writes
its overrides.

A :class:`Job` is (scene file, overrides, point id, output folder). ``renderlab batch``
runs jobs (:mod:`renderlab.batch.jobs`) and leaves ``job.json`` in each job's folder; the
report reads those folders back into jobs without running anything, so the job's shape
lives here, below both.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

__all__ = ["Job", "JOB_FILE", "override_text", "override_from_text"]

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
