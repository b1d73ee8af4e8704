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
number. NaN and infinity are rejected everywhere.

Model validators in ``schema.py`` may start a line of their ``ValueError`` message with a
field path relative to the model (``"width: ..."``, ``"objects[1].material: ..."``); each
line is reported as its own problem at that field's position.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Iterable, Optional

import yaml
from pydantic import ValidationError

from renderlab.config import overrides as ov
from renderlab.config.schema import Scene, _reference_problems
from renderlab.errors import SceneError

__all__ = ["load_scene", "scene_from_dict", "scene_dir", "scene_source", "validate_files",
           "parse_value"]

_MAX_REPR = 60


# --------------------------------------------------------------------------- YAML
def _scene_yaml(base):
    """A safe loader class on `base` with YAML 1.2 booleans, no timestamps, exponent floats."""
    cls = type("SceneYAML" + base.__name__, (base,), {"yaml_implicit_resolvers": {
        ch: [(tag, rx) for tag, rx in rs
             if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:timestamp")]
        for ch, rs in yaml.resolver.Resolver.yaml_implicit_resolvers.items()}})
    cls.add_implicit_resolver("tag:yaml.org,2002:bool",
                              re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
    cls.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
        list("-+0123456789."))
    cls.resolve = _fast_resolve
    return cls


_INT, _FLOAT = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_PLAIN_INT = re.compile(r"-?(?:0|[1-9][0-9]*)")
_PLAIN_FLOAT = re.compile(r"-?[0-9]+\.[0-9]+")


def _fast_resolve(self, kind, value, implicit):
    """Resolver short cut for the plain decimals that dominate large vertex lists."""
    if kind is yaml.ScalarNode and implicit[0]:
        if _PLAIN_INT.fullmatch(value):
            return _INT
        if _PLAIN_FLOAT.fullmatch(value):
            return _FLOAT
    return yaml.resolver.BaseResolver.resolve(self, kind, value, implicit)


_PyLoader = _scene_yaml(yaml.SafeLoader)                   # its syntax errors read better
_Loader = _scene_yaml(getattr(yaml, "CSafeLoader", yaml.SafeLoader))   # libyaml: fast


def _compose_with(cls, text: str):
    loader = cls(text)
    try:
        return loader.get_single_node(), loader
    finally:
        loader.dispose()


def _compose(text: str):
    """Compose one document: ``(node or None, loader)``. A syntax error is raised from the
    pure-Python parser, whose messages name the offending character."""
    try:
        return _compose_with(_Loader, text)
    except yaml.YAMLError as exc:
        if _Loader is _PyLoader:
            raise
        first = exc
    _compose_with(_PyLoader, text)      # raises its own (clearer) error, normally
    raise first


_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


class _Link:
    """A position entry for an aliased subtree: look positions up under `target` instead."""

    def __init__(self, target: tuple):
        self.target = target


class _Builder:
    """Turn a composed node tree into plain data, recording positions by data path."""

    def __init__(self, loader: yaml.SafeLoader):
        self.loader = loader
        self.entries: dict[tuple, Any] = {}      # path -> (line, col) | _Link | override text
        self.problems: list[tuple] = []          # (path, shown path, message, mark)
        self.unread: set[tuple] = set()          # paths whose value could not be read
        self._first: dict[int, tuple] = {}
        self._cache: dict[int, Any] = {}
        self._active: set[int] = set()

    @staticmethod
    def mark(node) -> tuple[int, int]:
        return node.start_mark.line + 1, node.start_mark.column + 1

    def value(self, node, path: tuple):
        if isinstance(node, yaml.ScalarNode):
            tag, text = node.tag, node.value
            if tag == _INT and _PLAIN_INT.fullmatch(text):
                return int(text)
            if tag == _FLOAT and _PLAIN_FLOAT.fullmatch(text):
                return float(text)
            try:
                return self.loader.construct_object(node, deep=True)
            except Exception as exc:               # any explicit tag's constructor failing
                reason = getattr(exc, "problem", None) or str(exc)
                self._problem(path, node, f"cannot read this value ({reason})", unread=True)
                return None
        key = id(node)
        if key in self._active:
            self._problem(path, node, "recursive alias: an anchor refers to itself", unread=True,
                          at=self.entries.get(path))
            return None
        if key in self._cache:
            self.entries[path] = _Link(self._first[key])
            return self._cache[key]
        if node.tag not in (_MAP, _SEQ):
            self._problem(path, node, f"unsupported tag {node.tag!r}", unread=True)
        self._active.add(key)
        self._first[key] = path
        if isinstance(node, yaml.SequenceNode):
            out = []
            for i, item in enumerate(node.value):
                self.entries[path + (i,)] = self.mark(item)
                out.append(self.value(item, path + (i,)))
        else:
            out = self.mapping(node, path)
        self._active.discard(key)
        self._cache[key] = out
        return out

    def mapping(self, node, path: tuple) -> dict:
        out, seen = {}, {}
        pairs = [(k, v) for k, v in node.value if k.tag == "tag:yaml.org,2002:merge"]
        for _, base in pairs:                      # '<<: *base' keys, explicit keys win
            self._merge(out, base, path)
        for knode, vnode in node.value:
            if knode.tag == "tag:yaml.org,2002:merge":
                continue
            if not isinstance(knode, yaml.ScalarNode):
                self._problem(path, knode, "expected a plain key, found a mapping or a list")
                continue
            k = self.value(knode, path)
            if k in seen:
                self._problem(path + (k,), knode, f"duplicate key {k!r} "
                              f"(first defined at line {seen[k]}; a key may appear once)",
                              shown=path)
            seen[k] = knode.start_mark.line + 1
            self.entries[path + (k,)] = self.mark(knode)
            out[k] = self.value(vnode, path + (k,))
        return out

    def _merge(self, out: dict, base, path: tuple) -> None:
        for b in base.value if isinstance(base, yaml.SequenceNode) else [base]:
            if not isinstance(b, yaml.MappingNode):
                self._problem(path, b, "'<<' merges mappings only")
                continue
            cached = id(b) in self._cache
            val = self._cache[id(b)] if cached else self.value(b, path)
            for k, v in (val or {}).items():
                if k not in out:
                    out[k] = v
                    if cached:
                        self.entries[path + (k,)] = _Link(self._first[id(b)] + (k,))

    def _problem(self, path, node, msg, shown=None, unread=False, at=None):
        at = at if isinstance(at, tuple) else self.mark(node)
        self.entries.setdefault(path, at)
        if unread:
            self.unread.add(path)
        self.problems.append((path, path if shown is None else shown, msg, at))


def _syntax_line(label: str, exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
    context = getattr(exc, "context", None)
    where = f"{label}:{mark.line + 1}:{mark.column + 1}" if mark else f"{label}:1:1"
    if context and not context.startswith("while"):
        problem = f"{context}, {problem}"
    elif context and getattr(exc, "context_mark", None) and exc.context_mark is not mark:
        problem += f" ({context} at line {exc.context_mark.line + 1})"
    return f"{where}: YAML syntax error: {problem}"


def parse_value(text: str):
    """Parse an override's value as a YAML flow scalar, sequence or mapping.

    Raises
    ------
    ValueError
        When `text` is not valid YAML or holds a duplicate key.
    """
    try:
        node, loader = _compose(text)
    except yaml.YAMLError as exc:
        raise ValueError(_syntax_line("value", exc).split(": ", 1)[1]) from None
    if node is None:
        return None
    builder = _Builder(loader)
    value = builder.value(node, ())
    if builder.problems:
        raise ValueError(builder.problems[0][2])
    return value


def _read_yaml(path: Path, label: str) -> tuple[Any, _Builder]:
    """Read and compose `path`; raise SceneError for unreadable files and YAML syntax."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise SceneError([f"{label}: cannot read the scene file: {exc.strerror or exc}"]) from None
    except UnicodeDecodeError as exc:
        raise SceneError([f"{label}: not a UTF-8 text file ({exc.reason} at byte {exc.start})"]
                         ) from None
    try:
        node, loader = _compose(text)
    except yaml.YAMLError as exc:
        raise SceneError([_syntax_line(label, exc)]) from None
    builder = _Builder(loader)
    data = None
    if node is not None:
        builder.entries[()] = builder.mark(node)
        data = builder.value(node, ())
    if data is None and not builder.problems:
        raise SceneError([f"{label}:1:1: the scene file is empty; expected a mapping with "
                          f"image, camera, materials and objects"])
    if not isinstance(data, dict):
        line, col = builder.mark(node)
        if builder.problems:
            raise SceneError([_line(label, at, shown, msg)
                              for _, shown, msg, at in builder.problems])
        raise SceneError([f"{label}:{line}:{col}: expected a mapping at the top level "
                          f"(image:, camera:, materials:, objects:, ...), "
                          f"found {show_value(data)}"])
    return data, builder


# --------------------------------------------------------------------------- formatting
_IDENT = re.compile(r"^[A-Za-z_][\w-]*$")


def path_text(path: Iterable) -> str:
    """``("objects", 2, "shape")`` -> ``"objects[2].shape"``; odd keys as ``['a.b']``."""
    out = ""
    for seg in path:
        if isinstance(seg, int) and not isinstance(seg, bool):
            out += f"[{seg}]"
        elif isinstance(seg, str) and _IDENT.match(seg):
            out += f".{seg}" if out else seg
        else:
            out += f"[{seg!r}]"
    return out


def show_value(value, limit: int = _MAX_REPR) -> str:
    """A short YAML-like rendering of `value` for messages, truncated to `limit` chars."""
    text = _flow(value, limit + 1, 0)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _flow(v, budget: int, depth: int) -> str:
    if depth > 8:
        return "..."
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return ".nan" if v != v else (".inf" if v > 0 else "-.inf")
    if isinstance(v, (dict, list, tuple)):
        items = v.items() if isinstance(v, dict) else v
        parts, used = [], 0
        for item in items:
            if isinstance(v, dict):
                k, x = item
                key = k if isinstance(k, str) and _IDENT.match(k) else _flow(k, budget, depth + 1)
                piece = key + ": " + _flow(x, budget - used, depth + 1)
            else:
                piece = _flow(item, budget - used, depth + 1)
            parts.append(piece)
            used += len(piece) + 2
            if used > budget:
                break
        o, c = ("{", "}") if isinstance(v, dict) else ("[", "]")
        return o + ", ".join(parts) + c
    return repr(v)


def _line(label: str, where, shown: tuple, msg: str) -> str:
    if isinstance(where, tuple):
        head = f"{label}:{where[0]}:{where[1]}: "
    elif isinstance(where, str):
        head = (f"{label}: " if label else "") + f"override {where!r}: "
    else:
        head = f"{label}: " if label else ""
    p = path_text(shown)
    return head + (f"{p}: {msg}" if p else msg)


def _where(entries: dict, path: tuple, depth: int = 0) -> Optional[tuple]:
    """(line, col) of `path`, or of its nearest ancestor with a position; through aliases."""
    for i in range(len(path), -1, -1):
        e = entries.get(path[:i])
        if isinstance(e, _Link):
            return _where(entries, e.target + path[i:], depth + 1) if depth < 50 else None
        if e is not None:
            return e
    return None


# --------------------------------------------------------------------------- pydantic errors
_EXPECTED = {
    "int_type": "an integer", "int_parsing": "an integer", "int_from_float": "a whole number",
    "float_type": "a number", "float_parsing": "a number",
    "finite_number": "a finite number (NaN and infinity are not allowed)",
    "bool_type": "true or false", "bool_parsing": "true or false",
    "string_type": "a string", "model_type": "a mapping", "model_attributes_type": "a mapping",
    "dict_type": "a mapping", "list_type": "a list", "tuple_type": "a list",
    "set_type": "a list", "none_required": "null",
}
_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
           "less_than_equal": "<="}
_REL_PATH = re.compile(r"^((?:[A-Za-z_]\w*|\[\d+\])(?:\.[A-Za-z_]\w*|\[\d+\])*): (.+)$")


def _walk_loc(loc: tuple) -> tuple[tuple, list, bool, dict]:
    """Pydantic `loc` -> (data path, schema type at each prefix, whether it names a key,
    ``{prefix length: (union type, tag)}`` where a union member was chosen)."""
    tp, path, types_, is_key, unions = Scene, [], [Scene], False, {}
    for seg in loc:
        members = ov.union_members(tp)
        if members is not None and len(members) > 1:
            unions[len(path)] = (tp, seg)
            tp = ov.pick_member(tp, seg)            # a union's tag segment: not in the data
            types_[-1] = tp
            continue
        if seg == "[key]":
            is_key = True
            continue
        path.append(seg)
        tp = ov.schema_child(tp, seg)
        types_.append(tp)
    return tuple(path), types_, is_key, unions


def _unknown_key(key, parent, union) -> str:
    msg = f"unknown key {key!r}{ov.suggest(key, ov.field_names(parent))}"
    if union is not None:
        tp, tag = union
        owners = [t for m in ov.union_members(tp) or [] if key in ov.field_names(m)
                  for t in ov.member_tags(m)[:1]]
        if owners:
            msg = (f"unknown key {key!r} for type {tag!r}; it applies to type "
                   f"{' / '.join(map(repr, owners))} only")
    return msg


def _noun(tp) -> str:
    base = ov.unwrap(tp)
    return {int: "an integer", float: "a number"}.get(base, "a value")


def _fixed_tuple(tp) -> str | None:
    from typing import get_args, get_origin
    base = ov.unwrap(tp)
    if get_origin(base) is not tuple or Ellipsis in get_args(base):
        return None
    n, kinds = len(get_args(base)), {ov.unwrap(a) for a in get_args(base)}
    return f"a list of {n} {'numbers' if kinds <= {int, float} else 'items'}"


def _describe(err: dict) -> list[tuple[tuple, tuple, str]]:
    """One pydantic error -> [(path for the position, path shown, message)]."""
    kind, ctx, inp = err["type"], err.get("ctx") or {}, err.get("input")
    path, types_, is_key, unions = _walk_loc(tuple(err["loc"]))
    tp, parent = types_[-1], types_[-2] if len(types_) > 1 else None
    found = f", found {show_value(inp)}"
    if is_key:
        what = _EXPECTED.get(kind, "a valid key")
        return [(path, path[:-1], f"invalid key {show_value(path[-1])}: expected {what}")]
    if kind == "missing" and path and isinstance(path[-1], int) and _fixed_tuple(parent):
        return [(path[:-1], path[:-1], f"expected {_fixed_tuple(parent)}{found}")]
    if kind == "missing":
        return [(path, path[:-1], f"missing required key {path[-1]!r}")]
    if kind == "extra_forbidden":
        return [(path, path[:-1], _unknown_key(path[-1], parent, unions.get(len(path) - 1)))]
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tags = ov.union_tags(tp) or re.findall(r"'([^']*)'", ctx.get("expected_tags", ""))
        allowed = ", ".join(tags)
        if kind == "union_tag_not_found":
            return [(path, path, f"missing key 'type'; expected one of {allowed}")]
        tag = inp.get("type", ctx.get("tag")) if isinstance(inp, dict) else ctx.get("tag")
        hint = ov.suggest(tag, tags) if isinstance(tag, str) else ""
        return [(path + ("type",), path + ("type",),
                 f"expected one of {allowed}, found {show_value(tag)}{hint}")]
    if kind in ("value_error", "assertion_error"):
        msg = re.sub(r"^(Value error|Assertion failed), ", "", err["msg"])
        if not isinstance(inp, dict):
            return [(path, path, msg + found)]
        return [(path + rel, path + rel, text)
                for rel, text in map(_split_rel, msg.splitlines())]
    if kind in ("too_short", "too_long", "tuple_type") and _fixed_tuple(tp):
        return [(path, path, f"expected {_fixed_tuple(tp)}{found}")]
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length" if kind == "too_short" else "max_length")
        bound = "at least" if kind == "too_short" else "at most"
        return [(path, path, f"expected {bound} {n} item{'s' if n != 1 else ''}{found}")]
    if kind in _BOUNDS:
        bound = next(iter(ctx.values()), "?")
        return [(path, path, f"expected {_noun(tp)} {_BOUNDS[kind]} {bound}{found}")]
    if kind == "string_too_short" and ctx.get("min_length") == 1:
        return [(path, path, f"expected a non-empty string{found}")]
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", ctx.get("expected", ""))
        hint = ov.suggest(inp, choices) if isinstance(inp, str) else ""
        return [(path, path, f"expected one of {ctx.get('expected')}{found}{hint}")]
    if kind in _EXPECTED:
        return [(path, path, f"expected {_EXPECTED[kind]}{found}")]
    msg = err["msg"]
    msg = "expected " + msg[len("Input should be "):] if msg.startswith("Input should be ") else msg
    return [(path, path, msg + found)]


def _nonfinite(value, path=(), _stack=frozenset()) -> Iterable[tuple]:
    """Paths of NaN / infinite floats in `value` (cycles, possible in Python data, skipped)."""
    if isinstance(value, float) and not math.isfinite(value):
        yield path
    elif isinstance(value, (dict, list, tuple)) and id(value) not in _stack:
        items = value.items() if isinstance(value, dict) else enumerate(value)
        for k, v in items:
            yield from _nonfinite(v, path + (k,), _stack | {id(value)})


def _raw_references(data: dict) -> list[str]:
    """The schema's material / name checks on raw data: its validator runs only when all
    else is valid, and these problems should not wait for the next run."""
    mats, objs = data.get("materials"), data.get("objects")
    if not isinstance(mats, dict) or not isinstance(objs, list):
        return []
    pairs = [(o.get("material"), o.get("name")) if isinstance(o, dict) else (None, None)
             for o in objs]
    return _reference_problems(mats, pairs)


def _sweep_paths(data: dict) -> list[tuple]:
    """Sweep keys are override paths: check them against the schema now."""
    sweep = data.get("sweep")
    out = []
    if isinstance(sweep, dict):
        for key in sweep:
            _, _, bad = ov.apply_with_origins(data, [(str(key), None)])
            out += [(("sweep", key), ("sweep", key), b.split(": ", 1)[1]) for b in bad]
    return out


# --------------------------------------------------------------------------- building
def _split_rel(line: str) -> tuple[tuple, str]:
    """``"objects[1].material: unknown ..."`` -> (("objects", 1, "material"), "unknown ...")."""
    m = _REL_PATH.match(line)
    if not m:
        return (), line
    segs = re.findall(r"[A-Za-z_]\w*|\[\d+\]", m.group(1))
    return tuple(int(s[1:-1]) if s.startswith("[") else s for s in segs), m.group(2)


def _schema_problems(data: dict, quiet: set) -> tuple[Optional[Scene], list[tuple]]:
    """Validate; return the scene (or None) and (position path, shown path, message) items."""
    nan = set(_nonfinite(data))
    found = [(p, p, "expected a finite number (NaN and infinity are not allowed), "
              f"found {show_value(_get(data, p))}") for p in sorted(nan, key=str)]
    found += _sweep_paths(data)
    try:
        return Scene.model_validate(data), found
    except ValidationError as exc:
        skip = nan | quiet                    # already reported: no knock-on errors below
        for err in exc.errors():
            found += [item for item in _describe(err)
                      if not any(item[0][:len(q)] == q for q in skip)]
    found += [(rel, rel, msg) for rel, msg in map(_split_rel, _raw_references(data))]
    return None, found


def _build(data: dict, builder: Optional[_Builder], label: str, source: Optional[Path],
           overrides: Iterable, check_files: bool = False) -> Scene:
    """Apply overrides, default the name, validate; raise every problem as one SceneError."""
    entries = builder.entries if builder else {}
    lines = [(at, _line(label, at, shown, msg)) for _, shown, msg, at in
             (builder.problems if builder else [])]
    data, origins, bad = ov.apply_with_origins(data, overrides)
    lines += [("override", f"{label}: {b}" if label else b) for b in bad]
    if source is not None and data.get("name") is None:
        data["name"] = source.stem
    scene, found = _schema_problems(data, builder.unread if builder else set())
    if scene is not None and check_files:
        found += [(p, p, f"mesh file not found: {source.parent / _get(data, p)}")
                  for p in _missing_meshes(scene, source.parent)]
    for pos, shown, msg in found:
        where = _origin(origins, pos) or _where(entries, pos)
        if msg.startswith(("missing required key", "unknown key")) and not isinstance(where, str):
            where = origins.get(pos[:-1] + ("type",), where)    # an override switched the type
        lines.append((where, _line(label, where, shown, msg)))
    if lines:
        raise SceneError(_ordered(lines))
    scene._source = source
    return scene


def _origin(origins: dict, path: tuple) -> Optional[str]:
    """The override that set `path` or a container above it (the longest such), if any."""
    for i in range(len(path), -1, -1):
        if path[:i] in origins:
            return origins[path[:i]]
    return None


def _missing_meshes(scene: Scene, folder: Path) -> list[tuple]:
    """Paths ``objects[i].shape.path`` whose mesh file does not exist under `folder`."""
    return [("objects", i, "shape", "path") for i, obj in enumerate(scene.objects)
            if getattr(obj.shape, "type", None) == "mesh"
            and not (folder / obj.shape.path).is_file()]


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
def load_scene(path, overrides: Iterable = ()) -> Scene:
    """Read, override and validate one scene file.

    Parameters
    ----------
    path : str or Path
        The YAML scene file (``shared/design/scene-format.md``).
    overrides : iterable of str or (str, object)
        ``"dotted.path=value"`` strings applied before validation (see
        :func:`renderlab.config.apply_overrides`).

    Returns
    -------
    Scene
        Frozen and validated; ``name`` defaults to the file's stem, and
        :func:`scene_dir` gives the folder mesh paths are relative to (mesh files must
        exist there).

    Raises
    ------
    SceneError
        Every problem found, one ``file:line:col: path: message`` line each.
    """
    path = Path(path)
    data, builder = _read_yaml(path, str(path))
    return _build(data, builder, str(path), path.absolute(), overrides, check_files=True)


def scene_from_dict(data, source=None, overrides: Iterable = ()) -> Scene:
    """Validate a scene given as Python data, with the loader's error format.

    Parameters
    ----------
    data : mapping
        The scene as the YAML file would hold it.
    source : str or Path, optional
        A file to attribute it to: names the scene (its stem) and sets :func:`scene_dir`;
        error lines then start with it (without line numbers).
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
    """The absolute path of the file `scene` was loaded from, or None if built in Python."""
    return getattr(scene, "_source", None)


def scene_dir(scene: Scene) -> Path:
    """The folder `scene`'s relative paths (meshes) resolve against: its file's, else cwd."""
    src = scene_source(scene)
    return src.parent if src is not None else Path.cwd()


def validate_files(paths: Iterable) -> list[str]:
    """Load each scene file; return all problem lines (empty when every file is valid)."""
    problems: list[str] = []
    for p in paths:
        try:
            load_scene(p)
        except SceneError as exc:
            problems += exc.problems
    return problems
