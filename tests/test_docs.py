"""The checkout documents itself: ``docs/scene-format.md`` is the generator's output for the
schema and the registries as they are, it names every key and method, and the docs link
only to files inside the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from pydantic import BaseModel

from renderlab.config import docs, schema
from renderlab.config._schema_walk import field_names
from renderlab.config.loader import load_scene
from renderlab.errors import SceneError
from renderlab.registry import SHADING, VISIBILITY, Method, MethodOptions

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "scene-format.md"


@pytest.fixture(scope="module")
def generated() -> str:
    return docs.generate()


@pytest.fixture(scope="module")
def committed() -> str:
    assert DOC.is_file(), "docs/scene-format.md is missing: run `make docs`"
    return DOC.read_text(encoding="utf-8")


def _table_keys(text: str) -> set[str]:
    """The first cell of every table row: ``| `key` | ...``."""
    return set(re.findall(r"^\| `([^`]+)` \|", text, re.M))


def test_scene_format_doc_is_current(generated, committed):
    """The committed page is what the schema and the registries make now."""
    if committed != generated:
        import difflib
        diff = "\n".join(list(difflib.unified_diff(
            committed.splitlines(), generated.splitlines(), "docs/scene-format.md",
            "generated", lineterm="", n=0))[:30])
        pytest.fail(f"docs/scene-format.md is stale; run `make docs`:\n{diff}")


def test_check_reports_a_stale_file(tmp_path, generated, capsys):
    """``--check`` passes on the generated text and fails once a line differs."""
    page = tmp_path / "scene-format.md"
    assert docs.main(["--out", str(page)]) == 0 and page.read_text() == generated
    assert docs.main(["--check", "--out", str(page)]) == 0 and docs.is_current(page)
    page.write_text(generated.replace("| `fov` |", "| `fovy` |", 1))
    assert docs.main(["--check", "--out", str(page)]) == 1 and not docs.is_current(page)
    assert "stale; run `make docs`" in capsys.readouterr().err
    assert not docs.is_current(tmp_path / "missing.md")


def test_every_top_level_key_is_in_the_doc(committed):
    keys = _table_keys(committed.split("## Top-level keys", 1)[1].split("\n## ", 1)[0])
    assert set(field_names(schema.Scene)) == keys
    assert "source" not in keys                      # set by the loader, not a scene key
    for key in field_names(schema.Scene):
        assert f"\n## {key}\n" in committed or key in ("name",), key


def test_every_key_of_every_block_is_in_the_doc(committed):
    rows = _table_keys(committed)
    models = [schema.Image, schema.PerspectiveCamera, schema.OrthographicCamera,
              schema.Material, schema.SceneObject, schema.Transform, schema.Rotation,
              schema.RenderSettings, schema.DepthCue, schema.Output, schema.Reference,
              schema.Expect, *docs._members(schema.Shape), *docs._members(schema.Light),
              *VISIBILITY.options_models().values(), *SHADING.options_models().values()]
    for model in models:
        missing = set(model.model_fields) - rows
        assert not missing, f"{model.__name__}: {sorted(missing)} not documented"
    for tag in schema.SHAPE_TYPES:
        assert f"#### shape type: {tag}\n" in committed
    for light in docs._members(schema.Light):
        assert f"### light type: {docs._tag(light)}\n" in committed


def test_every_registered_method_is_in_the_doc(committed):
    rows = _table_keys(committed)
    for registry in (VISIBILITY, SHADING):
        for name in registry.names(planned=True):
            assert name in rows, f"{registry.stage} method {name!r} not documented"
        for method in registry.values():
            assert method.summary.partition(":")[2].strip() in committed


def test_a_method_registered_now_is_documented_with_its_options():
    class ToyOptions(MethodOptions):
        #: How many tiles the toy splits the view into.
        tiles: int = 16

    VISIBILITY.register(Method("toy_tiles", "visibility", lambda *a, **k: None,
                               "toy tiles: the depth buffer, tile by tile", options=ToyOptions))
    try:
        text = docs.generate()
    finally:
        VISIBILITY.unregister("toy_tiles")
    assert "| `toy_tiles` | toy tiles: the depth buffer, tile by tile |" in text
    assert "### render.toy_tiles\n" in text
    assert "| `tiles` | integer |  | `16` | How many tiles the toy splits the view into. |" in text
    assert "toy_tiles" not in docs.generate()


def test_an_undocumented_key_stops_the_generator():
    class Bare(BaseModel):
        width: int = 1

    writer = docs._Writer()
    with pytest.raises(docs.DocsError, match=r"Bare\.width: no description; add a `#:`"):
        writer.rows(Bare, "block", "bare")

    class NoExample(BaseModel):
        #: A key with neither an example nor a default.
        height: int

    with pytest.raises(docs.DocsError, match=r"NoExample\.height: no example and no default"):
        writer.rows(NoExample, "block", "bare")


@pytest.mark.parametrize("written, override, message", [
    ("color", "materials.red.color=[1, 0, 0]", "unknown key 'color'"),
    ("radius", "objects[0].shape={type: sphere, radius: 2}", "unknown key 'radius'"),
    ("type: box", "objects[0].shape={type: box}", "found 'box'"),
    ("intensity", "lights=[{type: area, center: [0, 4, 0], u: [1, 0, 0], v: [0, 0, 1], "
                  "intensity: 4}]", "unknown key 'intensity' for type 'area'"),
])
def test_the_keys_the_doc_calls_wrong_are_refused(tmp_path, committed, written, override,
                                                  message):
    """What "Keys that are not in the format" lists is refused, and the page lists it."""
    scene = tmp_path / "s.yaml"
    scene.write_text("image: {width: 8, height: 8}\ncamera: {origin: [0, 0, 5], target: "
                     "[0, 0, 0]}\nmaterials: {red: {kd: 0.5}}\nobjects:\n"
                     "  - {shape: {type: sphere}, material: red}\n")
    with pytest.raises(SceneError, match=re.escape(message)):
        load_scene(scene, [override])
    section = committed.split("## Keys that are not in the format", 1)[1].split("\n## ", 1)[0]
    assert f"| `{written}` |" in section


def _links(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    return re.findall(r"\]\(([^)\s]+)\)", text)


@pytest.mark.parametrize("name", ["README.md", "docs/scene-format.md", "docs/design.md",
                                  "docs/internals.md"])
def test_the_docs_link_only_inside_the_repository(name):
    path = ROOT / name
    text = path.read_text(encoding="utf-8")
    assert not re.search(r"\.\.[/\\]shared|shared[/\\]design", text), f"{name}: a link outside"
    for target in _links(path):
        if target.startswith(("http://", "https://", "#", "mailto:")):
            continue
        file = target.split("#", 1)[0]
        resolved = (path.parent / file).resolve()
        assert resolved.is_relative_to(ROOT), f"{name}: link {target} leaves the repository"
        assert resolved.exists(), f"{name}: link {target} points at nothing"


def test_in_page_anchors_exist(committed):
    anchors = {docs._Writer.slug(h) for h in re.findall(r"^#+ (.+)$", committed, re.M)}
    for target in re.findall(r"\]\(#([^)]+)\)", committed):
        assert target in anchors, f"#{target}"
