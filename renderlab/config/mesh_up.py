"""Which way is up in a mesh file: the default scene stands the mesh upright.

renderlab's world is y-up (the default camera's ``up`` is +y). Mesh files disagree: glTF
is y-up by its specification, while OBJ, PLY and STL have no convention (CAD tools and the
Utah teapot's original data are z-up). :func:`choose_up` decides, in this order:

1. ``--up x|y|z`` given: that axis.
2. The file's own word: glTF's specification; a PLY header comment or an OBJ comment
   naming the up axis (``z is up``, ``Z-up``, ``up_axis: Z``).
3. A base: the faces within :data:`BASE_BAND` (of the bounding-box diagonal) of the
   mesh's lowest point along an axis whose normals point down that axis, to within
   :data:`BASE_DEG` degrees (the teapot's bottom; a cylinder's cap; the underside of a
   torus lying flat). Things are modelled standing on their base, so the axis whose base
   holds at least :data:`BASE_MIN` of the surface area, and :data:`BASE_LEAD` times as
   much as either other axis's, is up.
4. Otherwise y-up, said to be a guess (a sphere or a cube has no preferred side).

The default scene applies the choice as the object's rotation (:func:`up_rotation`), so
the printed scene shows it and reproduces the render.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["UpChoice", "choose_up", "up_rotation", "file_up_hint", "base_areas",
           "UP_AXES", "BASE_BAND", "BASE_DEG", "BASE_MIN", "BASE_LEAD"]

UP_AXES = ("x", "y", "z")
#: A base face lies within this fraction of the bounding-box diagonal of the lowest point.
BASE_BAND = 0.02
#: A base face's normal is within this many degrees of straight down.
BASE_DEG = 10.0
#: A base holds at least this fraction of the surface area (a sphere's "base" holds 0.5%).
BASE_MIN = 0.03
#: ... and this many times the area of either other axis's base (a box's are equal).
BASE_LEAD = 3.0

#: The rotation (scene-file form) that turns each axis to +y; y needs none.
_ROTATION = {"x": {"axis": [0.0, 0.0, 1.0], "angle": 90.0},
             "z": {"axis": [1.0, 0.0, 0.0], "angle": -90.0}}
#: The matrices of :data:`_ROTATION` (applied as ``R @ v``).
_MATRIX = {"x": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
           "y": np.eye(3),
           "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])}
#: "z is up", "Z-up", "zup", "up axis: z", "up_axis = Z", "up: z" in a comment.
_HINT = re.compile(r"(?<![a-z0-9])(?:([xyz])(?:[\s_-]*is)?[\s_-]*up(?![a-z])"
                   r"|up(?:[\s_-]*axis)?\s*[:=]?\s*([xyz])(?![a-z0-9]))", re.IGNORECASE)


@dataclass(frozen=True)
class UpChoice:
    """The up axis of a mesh's default scene and why."""

    #: ``"x"``, ``"y"`` or ``"z"``.
    axis: str
    #: ``"option"`` (--up), ``"file"`` (its format or its comments), ``"detected"`` (a
    #: base) or ``"default"`` (no clear evidence: y-up kept).
    source: str
    #: One clause with the evidence.
    reason: str

    @property
    def rotation(self):
        """The object's ``transform.rotate`` entry (None for y-up)."""
        return up_rotation(self.axis)

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float64: the rotation of :attr:`rotation`, as ``R @ v``."""
        return _MATRIX[self.axis].copy()


def up_rotation(axis: str):
    """The scene-file rotation that turns ``axis`` ("x", "y", "z") to +y: None for y."""
    rot = _ROTATION.get(axis)
    return None if rot is None else {"axis": list(rot["axis"]), "angle": rot["angle"]}


def choose_up(path, vertices, faces, up=None) -> UpChoice:
    """Decide which axis of a mesh file is up (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The mesh file (its suffix and comments are read for hints).
    vertices : (n, 3) float64
    faces : (m, 3) int64
    up : {"x", "y", "z"}, optional
        Given on the command line: it wins.

    Returns
    -------
    UpChoice
    """
    if up is not None:
        if up not in UP_AXES:
            raise ValueError(f"--up: expected x, y or z, found {up!r}")
        return UpChoice(up, "option", f"{up}-up: --up {up}")
    hint = file_up_hint(path)
    if hint is not None:
        return UpChoice(hint[0], "file", f"{hint[0]}-up: {hint[1]}")
    areas = base_areas(vertices, faces)
    order = np.argsort(-areas, kind="stable")
    best, second = int(order[0]), float(areas[order[1]])
    shares = ", ".join(f"{a} {_pct(s)}" for a, s in zip(UP_AXES, areas))
    others = ", ".join(f"{a} {_pct(s)}" for k, (a, s) in enumerate(zip(UP_AXES, areas))
                       if k != best)
    if areas[best] >= BASE_MIN and areas[best] >= BASE_LEAD * second:
        axis = UP_AXES[best]
        return UpChoice(axis, "detected",
                        f"detected {axis}-up: it rests on a base at its lowest {axis} "
                        f"({_pct(areas[best])} of the surface faces within {BASE_DEG:g} deg of "
                        f"-{axis} there; along the others {others}); --up to change")
    return UpChoice("y", "default",
                    f"kept y-up (a guess): no axis has a clear base at its lowest point "
                    f"(surface facing within {BASE_DEG:g} deg of down there: {shares}; a base "
                    f"needs {BASE_MIN:.0%} and {BASE_LEAD:g} times the others'); --up x|z "
                    f"to change")


def _pct(share: float) -> str:
    return f"{100.0 * share:.1f}%"


def base_areas(vertices, faces) -> np.ndarray:
    """(3,) float64: for x, y and z, the fraction of the surface area that is a base
    at the mesh's lowest point along that axis: faces wholly within :data:`BASE_BAND` of
    the bounding-box diagonal above the minimum, with normals within :data:`BASE_DEG` of
    minus the axis (as wound: the file's faces are counter-clockwise seen from outside)."""
    v = np.asarray(vertices, np.float64)
    corners = v[np.asarray(faces, np.int64).reshape(-1, 3)]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    double_area = np.linalg.norm(cross, axis=1)
    total = double_area.sum()
    if not len(corners) or total <= 0:
        return np.zeros(3)
    used = corners.reshape(-1, 3)
    low = used.min(axis=0)
    band = BASE_BAND * float(np.linalg.norm(used.max(axis=0) - low))
    down = math.cos(math.radians(BASE_DEG))
    out = np.zeros(3)
    for k in range(3):
        near = corners[:, :, k].max(axis=1) <= low[k] + band
        facing = -cross[:, k] >= down * double_area
        out[k] = double_area[near & facing & (double_area > 0)].sum() / total
    return out


def file_up_hint(path):
    """``(axis, why)`` when the file itself says which axis is up, else None: glTF (y, by
    its specification), or a PLY header comment / an OBJ comment line (among its first
    200 lines) naming one."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".gltf", ".glb"):
        return "y", "glTF is y-up by its specification"
    if suffix not in (".ply", ".obj"):
        return None
    try:
        with open(path, "rb") as fh:
            head = fh.read(16384)
    except OSError:
        return None
    if suffix == ".ply":
        text = head.split(b"end_header", 1)[0].decode("latin-1")
        words = [line.split(None, 1) for line in text.splitlines()]
        comments = [w[1] for w in words if len(w) == 2 and w[0] in ("comment", "obj_info")]
        kind = "PLY header"
    else:
        lines = head.decode("latin-1").splitlines()[:200]
        comments = [line[1:] for line in lines if line.startswith("#")]
        kind = "OBJ comment"
    for line in comments:
        found = _HINT.search(line)
        if found:
            axis = (found.group(1) or found.group(2)).lower()
            return axis, f"the file says so ({kind}: {line.strip()[:60]!r})"
    return None
