"""Shared fixtures for the scene-loader tests (fixtures only: never import this module)."""

import textwrap

import pytest

from renderlab.errors import SceneError

#: The smallest valid scene; tests rely on its line numbers.
MINIMAL = """\
image: {width: 64, height: 48}
camera: {type: perspective, origin: [0, 0, 5], target: [0, 0, 0]}
materials:
  red: {kd: [0.8, 0.1, 0.1]}
objects:
  - {shape: {type: sphere}, material: red}
"""


@pytest.fixture
def minimal() -> str:
    """The text of a minimal valid scene (6 lines)."""
    return MINIMAL


@pytest.fixture
def write(tmp_path):
    """``write(text, name="scene.yaml") -> Path``: a dedented scene file in tmp_path."""
    def _write(text, name="scene.yaml"):
        path = tmp_path / name
        path.write_text(textwrap.dedent(text))
        return path
    return _write


@pytest.fixture
def problems():
    """``problems(fn, *args) -> list[str]``: call fn, require a SceneError, return its lines."""
    def _problems(fn, *args, **kwargs):
        with pytest.raises(SceneError) as info:
            fn(*args, **kwargs)
        assert info.value.problems, "a SceneError must carry at least one problem"
        assert str(info.value) == "\n".join(info.value.problems)
        for line in info.value.problems:
            assert "\n" not in line and "Traceback" not in line
        return info.value.problems
    return _problems


@pytest.fixture
def problem(problems):
    """Like ``problems`` but requires exactly one problem and returns it."""
    def _problem(fn, *args, **kwargs):
        lines = problems(fn, *args, **kwargs)
        assert len(lines) == 1, lines
        return lines[0]
    return _problem


@pytest.fixture
def at():
    """``at(path, line, token) -> "path:line:col"``: col is where `token` starts on that line
    (1-based), so expected positions stay readable and exact."""
    def _at(path, line, token):
        text = path.read_text().splitlines()[line - 1]
        assert token in text, (token, text)
        return f"{path}:{line}:{text.index(token) + 1}"
    return _at
