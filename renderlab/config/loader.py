"""Load a scene file into a validated :class:`~renderlab.config.schema.Scene`.

YAML is read safely (``yaml.SafeLoader``'s composer and scalar constructors, never
``yaml.load``) and walked node by node so that every mapping key and sequence item keeps
its (line, column). A pydantic error location then maps to ``file:line:col``; every
problem is one line::

    scenes/a.yaml:14:7: objects[2].material: unknown material 'rde' (did you mean 'red'?); ...
    scenes/a.yaml: override 'image.width=0': image.width: expected an integer > 0, found 0

and all of a file's problems are raised together as one :class:`~renderlab.errors.SceneError`.

Scalars follow YAML 1.2 where 1.1 surprises: only ``true`` / ``false`` are booleans (so
``backface_culling: on`` is the string ``'on'``), dates stay strings, and ``1e-3`` is a
number. NaN and infinity are rejected everywhere, and so is any number beyond
``TOL.max_magnitude`` (1e15) in magnitude, whose products would overflow. :func:`load_scene`
also reads every mesh file, so that a scene that validates is one that loads.

Model validators in ``schema.py`` may start a line of their ``ValueError`` message with a
field path relative to the model (``"width: ..."``, ``"objects[1].material: ..."``); each
line is reported as its own problem at that field's position.

This module builds the scene and holds the public API; the parts live in private modules:
``_yaml`` (reading with positions), ``_messages`` (the line format), ``_pydantic_errors``
(pydantic errors as those lines) and ``_schema_walk`` (navigating the schema's types).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Optional

from pydantic import ValidationError

from renderlab.config._messages import format_line, path_text, show_value
from renderlab.config._pydantic_errors import describe, split_rel, walk_loc
from renderlab.config._yaml import MAX_NESTING, Builder, parse_value, position, read_yaml
from renderlab.config.light_objects import source_problems
from renderlab.config.mesh_scene import default_scene, is_mesh_path
from renderlab.config.overrides import apply_with_origins
from renderlab.config.schema import Scene, _reference_problems
from renderlab.errors import SceneError
from renderlab.tolerances import TOL

__all__ = ["load_scene", "scene_from_dict", "scene_dir", "scene_source", "validate_files",
           "parse_value"]


# --------------------------------------------------------------------------- checks
_LIMIT = f"{TOL.max_magnitude:.0e}".replace("e+", "e")
_BAD_NUMBER = {
    "nonfinite": "expected a finite number (NaN and infinity are not allowed)",
    "magnitude": f"expected a number between -{_LIMIT} and {_LIMIT} (larger magnitudes "
                 f"overflow the renderer's arithmetic)",
}
#: At most this many bad numbers are listed per container (a shared one is walked once).
_MAX_LISTED = 50


def _bad_values(value) -> list[tuple[tuple, str]]:
    """(path, kind) of the values a scene may not hold: ``"nonfinite"`` (NaN, infinity),
    ``"magnitude"`` (a number beyond ``TOL.max_magnitude``) and ``"deep"`` (Python data
    nested deeper than a file may be). Each container is walked once, so data that YAML
    aliases share costs its size, not its expansion; cycles (Python data) are skipped."""
    memo: dict[int, list] = {}
    active: set[int] = set()

    def walk(v, depth: int) -> list:
        if isinstance(v, bool):
            return []
        if isinstance(v, float):
            if not math.isfinite(v):
                return [((), "nonfinite")]
            return [((), "magnitude")] if abs(v) > TOL.max_magnitude else []
        if isinstance(v, int):
            return [((), "magnitude")] if abs(v) > TOL.max_magnitude else []
        if not isinstance(v, (dict, list, tuple)) or id(v) in active:
            return []
        if id(v) in memo:
            return memo[id(v)]
        if depth >= MAX_NESTING:
            return [((), "deep")]
        active.add(id(v))
        out = []
        for k, x in (v.items() if isinstance(v, dict) else enumerate(v)):
            out += [((k,) + rel, kind) for rel, kind in walk(x, depth + 1)]
            if len(out) > _MAX_LISTED:
                del out[_MAX_LISTED:]
                break
        active.discard(id(v))
        memo[id(v)] = out
        return out

    return walk(value, 0)


def _bad_value_message(data, path: tuple, kind: str) -> str:
    if kind == "deep":
        return (f"nested too deeply: more than {MAX_NESTING} levels of lists and mappings "
                f"(a scene needs fewer than 10)")
    return f"{_BAD_NUMBER[kind]}, found {show_value(_get(data, path))}"


def _in_data(data, path: tuple) -> tuple:
    """`path` cut where the data holds a scalar: the schema's grey shorthand (``kd: 0.6``)
    and scalar scale become three values, whose errors are the one scalar's."""
    node = data
    for i, seg in enumerate(path):
        if isinstance(node, dict):
            if seg not in node:
                return path
            node = node[seg]
        elif isinstance(node, list) and isinstance(seg, int) and -len(node) <= seg < len(node):
            node = node[seg]
        else:
            return path[:i] if not isinstance(node, (dict, list)) else path
    return path


def _raw_references(data: dict) -> list[str]:
    """The schema's material / name checks (and the names lights take from objects) on
    raw data: its validator runs only when all else is valid, and these problems should
    not wait for the next run."""
    mats, objs = data.get("materials"), data.get("objects")
    if not isinstance(mats, dict) or not isinstance(objs, list):
        return []
    pairs = [(o.get("material"), o.get("name")) if isinstance(o, dict) else (None, None)
             for o in objs]
    bad = _reference_problems(mats, pairs)
    lights = data.get("lights")
    for i, light in enumerate(lights if isinstance(lights, list) else []):
        name = light.get("from_object") if isinstance(light, dict) else None
        if isinstance(name, str) and name:
            bad += source_problems(f"lights[{i}]", name, objs, None)
    return bad


def _sweep_paths(data: dict) -> list[tuple]:
    """Sweep keys are override paths: check them against the schema now."""
    sweep = data.get("sweep")
    out = []
    if isinstance(sweep, dict):
        for key in sweep:
            _, _, bad = apply_with_origins(data, [(str(key), None)])
            out += [(("sweep", key), ("sweep", key), b.split(": ", 1)[1]) for b in bad]
    return out


# --------------------------------------------------------------------------- building
def _schema_problems(data: dict, quiet: set, source: Optional[Path]
                     ) -> tuple[Optional[Scene], list[tuple]]:
    """Validate `data` as the scene read from `source`; return the scene (or None) and
    (position path, shown path, message) items."""
    bad = dict(_bad_values(data))
    nan = set(bad)
    found = [(p, p, _bad_value_message(data, p, bad[p])) for p in sorted(nan, key=str)]
    found += _sweep_paths(data)
    # `source` is the loader's to set: written in the data it is an unknown key, listed
    # after pydantic's own errors as it was when pydantic rejected it
    errors = ([{"type": "extra_forbidden", "loc": ("source",), "input": data["source"]}]
              if "source" in data else [])
    try:
        scene = Scene.model_validate({**data, "source": source})
    except ValidationError as exc:
        scene, errors = None, exc.errors() + errors
    if not errors:
        return scene, found
    skip = nan | quiet                        # already reported: no knock-on errors below
    for err in errors:
        if err["type"] in ("value_error", "assertion_error") and nan:
            # a validator that combines fields (camera up x view direction) read a bad value
            model = walk_loc(tuple(err["loc"]))[0]
            if any(b[:len(model)] == model for b in nan):
                continue
        for pos, shown, msg in describe(err):
            cut = _in_data(data, pos)
            if len(cut) < len(pos):               # inside a scalar: report it once, there
                pos, shown = cut, shown[:len(cut)]
            if not any(pos[:len(q)] == q for q in skip):
                found.append((pos, shown, msg))
    found += [(rel, rel, msg) for rel, msg in map(split_rel, _raw_references(data))]
    return None, found


def _build(data: dict, builder: Optional[Builder], label: str, source: Optional[Path],
           overrides: Iterable, check_files: bool = False) -> Scene:
    """Apply overrides, default the name, validate; raise every problem as one SceneError."""
    entries = builder.entries if builder else {}
    lines = [(at, format_line(label, at, shown, msg)) for _, shown, msg, at in
             (builder.problems if builder else [])]
    data, origins, bad = apply_with_origins(data, overrides)
    lines += [("override", f"{label}: {b}" if label else b) for b in bad]
    if source is not None and data.get("name") is None:
        data["name"] = source.stem
    scene, found = _schema_problems(data, builder.unread if builder else set(), source)
    if scene is not None and check_files:
        found += _mesh_problems(scene, source.parent)
    for pos, shown, msg in found:
        where = _origin(origins, pos) or position(entries, pos)
        if msg.startswith(("missing required key", "unknown key")) and not isinstance(where, str):
            where = origins.get(pos[:-1] + ("type",), where)    # an override switched the type
        lines.append((where, format_line(label, where, shown, msg)))
    if lines:
        raise SceneError(_ordered(lines))
    return scene


def _origin(origins: dict, path: tuple) -> Optional[str]:
    """The override that set `path` or a container above it (the longest such), if any."""
    for i in range(len(path), -1, -1):
        if path[:i] in origins:
            return origins[path[:i]]
    return None


def _mesh_problems(scene: Scene, folder: Path) -> list[tuple]:
    """(path, path, message) for each ``objects[i].shape.path`` whose mesh file is missing,
    a folder or unusable: every mesh is read (and kept for the geometry stage), so that a
    scene that validates is one that renders."""
    from renderlab.scene.shapes.meshfile import MeshFileError, load_mesh

    out = []
    for i, obj in enumerate(scene.objects):
        if getattr(obj.shape, "type", None) != "mesh":
            continue
        p, target = ("objects", i, "shape", "path"), folder / obj.shape.path
        try:
            kind = "folder" if target.is_dir() else "file" if target.is_file() else None
        except (OSError, ValueError) as exc:        # a name too long, a NUL byte
            out.append((p, p, f"mesh path cannot be used: {getattr(exc, 'strerror', None) or exc}"
                              f" ({show_value(str(target))})"))
            continue
        if kind == "folder":
            out.append((p, p, f"mesh file is a folder, not a file: {target}"))
        elif kind is None:
            out.append((p, p, f"mesh file not found: {target}"))
        else:
            try:
                load_mesh(obj.shape.path, folder, where=path_text(p))
            except MeshFileError as exc:
                out.append((p, p, exc.detail))
    return out


def _get(data, path):
    for seg in path:
        data = data[seg]
    return data


def _ordered(lines: list[tuple]) -> list[str]:
    """File positions in reading order, then overrides, then the rest; no repeats."""
    def key(item):
        where = item[1][0]
        return (0, *where) if isinstance(where, tuple) else (1 if isinstance(where, str) else 2,)
    seen, out = set(), []
    for _, (_, text) in sorted(enumerate(lines), key=lambda it: (key(it), it[0])):
        if text not in seen:
            seen.add(text)
            out.append(text)
    return out


# --------------------------------------------------------------------------- public API
def load_scene(path, overrides: Iterable = (), up: Optional[str] = None) -> Scene:
    """Read, override and validate one scene file.

    Parameters
    ----------
    path : str or Path
        The YAML scene file (``docs/scene-format.md``), or a mesh file (OBJ,
        PLY, STL, glTF): its default scene (``config/mesh_scene.py``), the mesh framed.
    overrides : iterable of str or (str, object)
        ``"dotted.path=value"`` strings applied before validation (see
        :func:`renderlab.config.apply_overrides`).
    up : {"x", "y", "z"}, optional
        A mesh file's up axis (``--up``), turned to +y in its default scene; unset, it is
        detected. Only for mesh files.

    Returns
    -------
    Scene
        Frozen and validated; ``name`` defaults to the file's stem, ``source`` is the
        file's absolute path, and ``base_dir`` the folder mesh paths are relative to (mesh
        files must exist there). Loaded from a mesh file, ``mesh_scene`` says why the
        default scene is smooth or flat and which way is up.

    Raises
    ------
    SceneError
        Every problem found, one ``file:line:col: path: message`` line each.
    """
    path = Path(path)
    if is_mesh_path(path):  # a mesh file is a scene too: its default scene
        return _mesh_scene(path, overrides, up)
    if up is not None:
        raise SceneError([f"{path}: --up {up}: stands a mesh file's default scene upright; "
                          f"a scene file places its objects itself (objects[i].transform."
                          f"rotate)"])
    data, builder = read_yaml(path, str(path))
    return _build(data, builder, str(path), path.absolute(), overrides, check_files=True)


def _mesh_scene(path: Path, overrides: Iterable, up: Optional[str]) -> Scene:
    """A mesh file's default scene, validated, with its choices (``scene.mesh_scene``);
    ``overridden`` lists the choices that overrides changed."""
    if up is not None and up not in ("x", "y", "z"):
        raise SceneError([f"{path}: --up {up!r}: expected x, y or z"])
    data, note = default_scene(path, up=up)
    scene = _build(data, None, str(path), path.absolute(), overrides, check_files=True)
    obj = scene.objects[0]
    rotate = [r.model_dump(mode="json") for r in obj.transform.rotations]
    changed = [name for name, now, was in [
        ("objects[0].smooth", obj.smooth, data["objects"][0]["smooth"]),
        ("render.shading", scene.render.shading, data["render"]["shading"]),
        ("objects[0].transform.rotate", rotate,
         [_float_rotation(data["objects"][0].get("transform", {}).get("rotate"))]
         if "transform" in data["objects"][0] else [])] if now != was]
    scene._mesh_scene = {**note, **({"overridden": changed} if changed else {})}
    return scene


def _float_rotation(rot: dict) -> dict:
    return {"axis": [float(a) for a in rot["axis"]], "angle": float(rot["angle"])}


def scene_from_dict(data, source=None, overrides: Iterable = ()) -> Scene:
    """Validate a scene given as Python data, with the loader's error format.

    Parameters
    ----------
    data : mapping
        The scene as the YAML file would hold it.
    source : str or Path, optional
        A file to attribute it to: names the scene (its stem) and sets ``source`` (so
        ``base_dir``); error lines then start with it (without line numbers).
    overrides : iterable of str or (str, object)
        As for :func:`load_scene`.

    Raises
    ------
    SceneError
        Every problem found, one ``path: message`` line each.
    """
    label = str(source) if source is not None else ""
    if not isinstance(data, dict):
        head = f"{label}: " if label else ""
        raise SceneError([f"{head}expected a mapping at the top level, found {show_value(data)}"])
    src = Path(source).absolute() if source is not None else None
    return _build(dict(data), None, label, src, overrides)


def scene_source(scene: Scene) -> Optional[Path]:
    """The absolute path of the file `scene` was loaded from, or None if built in Python:
    ``scene.source``, kept as a function for existing callers."""
    return scene.source


def scene_dir(scene: Scene) -> Path:
    """The folder `scene`'s relative paths (meshes) resolve against: ``scene.base_dir``,
    kept as a function for existing callers."""
    return scene.base_dir


def validate_files(paths: Iterable) -> list[str]:
    """Load each scene file; return all problem lines (empty when every file is valid)."""
    problems: list[str] = []
    for p in paths:
        try:
            load_scene(p)
        except SceneError as exc:
            problems += exc.problems
    return problems
