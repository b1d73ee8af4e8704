"""The import graph of ``renderlab/`` runs one way: no circle between packages and no arrow
upward, counting every import, function-level ones included (read from the source with
``ast``, so a lazy import cannot hide one)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "renderlab"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set) -> set:
    """renderlab modules imported anywhere in ``path`` (relative imports resolved)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            subs = {f"{base}.{a.name}" for a in node.names} & modules
            found |= subs if subs else {base}     # `from renderlab import tolerances`
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return {m for m in found if m.split(".")[0] == "renderlab"}


def _graph() -> dict:
    """{module: set of renderlab modules it imports}, every module of the package."""
    paths = sorted(PACKAGE.rglob("*.py"))
    modules = {_module_name(p) for p in paths}
    return {_module_name(p): _imports(p, modules) for p in paths}


def _unit(module: str) -> str:
    """The package-level unit of a module: ``renderlab.shading.phong`` -> ``shading``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "renderlab"


GRAPH = _graph()


def _arrows(src: str, dst: str) -> list:
    return sorted((m, o) for m, outs in GRAPH.items() if _unit(m) == src
                  for o in outs if _unit(o) == dst)


def test_no_circle_between_packages():
    units: dict = {}
    for m, outs in GRAPH.items():
        units.setdefault(_unit(m), set()).update(_unit(o) for o in outs if _unit(o) != _unit(m))
    state: dict = {}

    def visit(u, trail):
        state[u] = "open"
        for v in sorted(units.get(u, ())):
            assert state.get(v) != "open", f"import circle: {' -> '.join(trail + [u, v])}"
            if v not in state:
                visit(v, trail + [u])
        state[u] = "done"

    for u in sorted(units):
        if u not in state:
            visit(u, [])


@pytest.mark.parametrize("src,dst", [
    ("visibility", "shading"), ("shading", "visibility"),
    ("reference", "report"), ("reference", "cli"), ("reference", "commands"),
    ("reference", "pipeline"), ("reference", "renderlab"),
    ("report", "cli"), ("report", "commands"), ("report", "pipeline"),
    ("metrics", "report"), ("metrics", "reference"), ("metrics", "pipeline"),
    ("raster", "visibility"), ("raster", "shading"), ("scene", "visibility"),
    ("registry", "visibility"), ("registry", "shading"), ("registry", "config"),
])
def test_no_arrow_runs_upward(src, dst):
    assert not _arrows(src, dst)


def test_the_pipeline_uses_only_the_public_face_of_config():
    private = [(m, o) for m, o in _arrows("pipeline", "config")
               if any(part.startswith("_") for part in o.split("."))]
    assert not private
    assert "._source" not in (PACKAGE / "pipeline.py").read_text()


def test_the_graph_is_read_from_function_level_imports_too():
    """The walker must see the pipeline's function-level imports (else it proves nothing)."""
    assert "renderlab.shading.stage" in GRAPH["renderlab.pipeline"]
