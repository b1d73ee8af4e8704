"""YAML reading for scene files and override values, keeping every node's position.

Text is composed with ``yaml.SafeLoader``'s composer and scalar constructors (never
``yaml.load``) and walked node by node by :class:`Builder`, which records the (line,
column) of every mapping key and sequence item by data path, reports duplicate keys,
non-scalar keys, bad merges and recursive aliases, and links an alias's subtree to the
positions of its anchor. :func:`position` then looks a data path up.

Hostile documents stop with one located line, in milliseconds: nesting deeper than
:data:`MAX_NESTING` levels (``[[[[...]]]]``), and aliases that would repeat more than
:data:`MAX_ALIAS_VALUES` values ("billion laughs": nine levels of nine aliases each are
~4e8 values from a file of under 1 kB).

Scalars follow YAML 1.2 where 1.1 surprises: only ``true`` / ``false`` are booleans (so
``backface_culling: on`` is the string ``'on'``), dates stay strings, and ``1e-3`` is a
number.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Optional

import yaml

from renderlab.config._messages import format_line, show_value
from renderlab.errors import SceneError

__all__ = ["Builder", "parse_value", "position", "read_yaml", "MAX_NESTING", "MAX_ALIAS_VALUES"]

#: Deepest nesting of lists and mappings a document may have. The schema's deepest value
#: (``objects[i].transform.rotate[j].axis[k]``) is 7 levels down; 64 leaves room for data in
#: sweep lists and keeps every recursive walk that follows (ours, pydantic's, PyYAML's
#: pure-Python composer) far inside Python's recursion limit.
MAX_NESTING = 64
#: Most values that aliases (``*name``) may add to a document by repeating anchored values.
#: Real scenes reuse a material, a transform or a vertex list (tens to thousands of values);
#: a document past this is a "billion laughs" that would take minutes to validate.
MAX_ALIAS_VALUES = 100_000

_TOO_DEEP = (f"nested too deeply: more than {MAX_NESTING} levels of lists and mappings "
             f"(a scene needs fewer than 10)")
_TOO_MANY = (f"aliases expand the document too far: repeating the anchored values would "
             f"make more than {MAX_ALIAS_VALUES} values (nested aliases multiply); write "
             f"the values out, or alias less deeply")


#: A nesting error names the path down to this many levels (then the line and column tell).
_SHOWN_DEPTH = 4


class _Nesting(Exception):
    """The document nests deeper than MAX_NESTING: where (data path, (line, col))."""

    def __init__(self, path: tuple, at: tuple):
        super().__init__(_TOO_DEEP)
        self.path, self.at = path, at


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
    pure-Python parser, whose messages name the offending character; nesting too deep for
    either composer (libyaml stops at 1000 levels, PyYAML's recursion sooner) raises
    :class:`_Nesting`."""
    try:
        return _compose_with(_Loader, text)
    except RecursionError:
        _raise_nesting(text, _PyLoader)
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        if "nesting depth" in str(exc) and mark is not None:
            _raise_nesting(text[:mark.index], _Loader)      # libyaml's limit: 1000 levels
        if _Loader is _PyLoader:
            raise
        first = exc
    try:
        _compose_with(_PyLoader, text)      # raises its own (clearer) error, normally
    except RecursionError:
        _raise_nesting(text, _PyLoader)
    raise first


def _raise_nesting(text: str, loader) -> None:
    """Raise :class:`_Nesting` at the first list or mapping deeper than MAX_NESTING, found
    from the parser's events (a loop, not a recursion); return if there is none. Given
    libyaml, `text` is cut where it gave up, so that its look-ahead does not give up again."""
    stack: list[list] = []                  # per open container: [is_map, key/index, want key]
    try:
        for ev in yaml.parse(text, Loader=loader):
            if isinstance(ev, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                stack.pop()
                continue
            if not isinstance(ev, yaml.NodeEvent):
                continue
            if stack and stack[-1][0]:
                top = stack[-1]
                top[2] = not top[2]
                if not top[2]:              # this node is a key
                    top[1] = ev.value if isinstance(ev, yaml.ScalarEvent) else "?"
                    continue
            elif stack:
                stack[-1][1] += 1
            if isinstance(ev, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                if len(stack) >= MAX_NESTING:
                    mark = ev.start_mark
                    raise _Nesting(tuple(e[1] for e in stack)[:_SHOWN_DEPTH],
                                   (mark.line + 1, mark.column + 1))
                stack.append([True, None, True] if isinstance(ev, yaml.MappingStartEvent)
                             else [False, -1, None])
    except yaml.YAMLError:
        return


_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


class _Link:
    """A position entry for an aliased subtree: look positions up under `target` instead."""

    def __init__(self, target: tuple):
        self.target = target


class Builder:
    """Turn a composed node tree into plain data, recording positions by data path."""

    def __init__(self, loader: yaml.SafeLoader):
        self.loader = loader
        self.entries: dict[tuple, Any] = {}      # path -> (line, col) | _Link | override text
        self.problems: list[tuple] = []          # (path, shown path, message, mark)
        self.unread: set[tuple] = set()          # paths whose value could not be read
        self._first: dict[int, tuple] = {}
        self._cache: dict[int, Any] = {}
        self._active: set[int] = set()
        self._size: dict[int, int] = {}           # node id -> values in its expanded subtree
        self._height: dict[int, int] = {}         # node id -> levels below it, expanded
        self._reach = 0                           # deepest path length built so far
        self._count = 0                           # values built so far, aliases expanded
        self._aliased = 0                         # of which repeated through aliases
        self._refused: set[str] = set()           # limits already reported (once each)

    @staticmethod
    def mark(node) -> tuple[int, int]:
        return node.start_mark.line + 1, node.start_mark.column + 1

    def value(self, node, path: tuple):
        self._count += 1
        self._reach = max(self._reach, len(path))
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
            if not self._alias_allowed(key, path, node):
                return None
            return self._cache[key]
        if len(path) >= MAX_NESTING:
            self._refuse("deep", path, node, _TOO_DEEP, at=self.mark(node))
            return None
        if node.tag not in (_MAP, _SEQ):
            self._problem(path, node, f"unsupported tag {node.tag!r}", unread=True)
        self._active.add(key)
        self._first[key] = path
        start, reach, self._reach = self._count, self._reach, len(path)
        if isinstance(node, yaml.SequenceNode):
            out = []
            for i, item in enumerate(node.value):
                self.entries[path + (i,)] = self.mark(item)
                out.append(self.value(item, path + (i,)))
        else:
            out = self.mapping(node, path)
        self._active.discard(key)
        self._cache[key] = out
        self._size[key] = self._count - start + 1
        self._height[key] = self._reach - len(path)
        self._reach = max(reach, self._reach)
        return out

    def _alias_allowed(self, key: int, path: tuple, node) -> bool:
        """Count an alias's repeated values; False (reported once) past MAX_ALIAS_VALUES."""
        size = self._size.get(key, 1) - 1
        self._count += size
        self._aliased += size
        if len(path) + self._height.get(key, 0) >= MAX_NESTING:   # aliases within aliases
            self._refuse("deep", path, node, _TOO_DEEP, at=self.entries.get(path))
            return False
        self._reach = max(self._reach, len(path) + self._height.get(key, 0))
        if self._aliased <= MAX_ALIAS_VALUES:
            return True
        self._refuse("aliases", path, node, _TOO_MANY, at=self.entries.get(path))
        return False

    def _refuse(self, kind: str, path: tuple, node, msg: str, at) -> None:
        """A limit's problem, reported at its first place only (its path shown to
        _SHOWN_DEPTH levels: the position is exact); later places are unread."""
        if kind in self._refused:
            self.unread.add(path)
            return
        self._refused.add(kind)
        self._problem(path, node, msg, unread=True, at=at, shown=path[:_SHOWN_DEPTH])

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
            if cached and not self._alias_allowed(id(b), path, b):
                continue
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
    except _Nesting as exc:
        raise ValueError(str(exc)) from None
    if node is None:
        return None
    builder = Builder(loader)
    value = builder.value(node, ())
    if builder.problems:
        raise ValueError(builder.problems[0][2])
    return value


def read_yaml(path: Path, label: str) -> tuple[Any, Builder]:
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
    except _Nesting as exc:
        raise SceneError([format_line(label, exc.at, exc.path, str(exc))]) from None
    builder = Builder(loader)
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
            raise SceneError([format_line(label, at, shown, msg)
                              for _, shown, msg, at in builder.problems])
        raise SceneError([f"{label}:{line}:{col}: expected a mapping at the top level "
                          f"(image:, camera:, materials:, objects:, ...), "
                          f"found {show_value(data)}"])
    return data, builder


def position(entries: dict, path: tuple, depth: int = 0) -> Optional[tuple]:
    """(line, col) of `path`, or of its nearest ancestor with a position; through aliases."""
    for i in range(len(path), -1, -1):
        e = entries.get(path[:i])
        if isinstance(e, _Link):
            return position(entries, e.target + path[i:], depth + 1) if depth < 50 else None
        if e is not None:
            return e
    return None

