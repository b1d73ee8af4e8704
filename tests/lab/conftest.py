"""Fixtures of the lab page's tests: a folder of scenes in a scratch working folder.

``scenes/overlap.yaml`` is the depth-buffer figure's two squares listed nearer-first (S1
then S2), so back-face detection alone, which draws faces in order without a depth test,
paints S2 over S1 where they overlap and the depth buffer does not: the two methods differ
exactly on the overlap, x in [-0.5, 0.5], y in [-0.8, 0.8].
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import ROOT

TINY = ["image.width=48", "image.height=36"]
OVERLAP = """\
image: {width: 200, height: 150, background: [0.0, 0.0, 0.0]}
camera: {type: orthographic, origin: [0, 0, 10], target: [0, 0, 0], height: 3}
materials:
  s1: {kd: [0.9, 0.2, 0.2]}
  s2: {kd: [0.2, 0.4, 0.9]}
objects:
  - name: S1
    shape: {type: polygons, vertices: [[-1.5, -0.8, 1], [0.5, -0.8, 1], [0.5, 0.8, 1], [-1.5, 0.8, 1]], faces: [[0, 1, 2, 3]]}
    material: s1
  - name: S2
    shape: {type: polygons, vertices: [[-0.5, -1, -1], [1.5, -1, -1], [1.5, 1, -1], [-0.5, 1, -1]], faces: [[0, 1, 2, 3]]}
    material: s2
lights:
  - {type: ambient, intensity: 0.2}
  - {type: directional, direction: [0, 0, -1], intensity: 0.8}
render: {visibility: zbuffer, shading: flat}
"""


def overlap_mask(width: int = 48, height: int = 36):
    """(H, W) bool: pixel centres inside both squares (closed form; none lies on an edge)."""
    import numpy as np

    j, i = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    half_w = 1.5 * width / height
    x = j / width * 2 * half_w - half_w
    y = 1.5 - i / height * 3
    return (np.abs(x) < 0.5) & (np.abs(y) < 0.8)


@pytest.fixture
def lab_dir(tmp_path, monkeypatch) -> Path:
    """A working folder with ``scenes/`` (overlap.yaml, the house mesh scene, a sweep in
    sub/, a symlink and a symlinked folder pointing out), ``outside/`` and ``out/``."""
    scenes, outside = tmp_path / "scenes", tmp_path / "outside"
    (scenes / "sub").mkdir(parents=True)
    outside.mkdir()
    (scenes / "overlap.yaml").write_text(OVERLAP)
    (scenes / "sub" / "sweep.yaml").write_text(
        OVERLAP + "sweep:\n  render.visibility: [zbuffer, scanline]\n")
    (outside / "secret.yaml").write_text(OVERLAP.replace("S1", "SECRET"))
    (outside / "house.obj").write_bytes((ROOT / "configs/meshes/house.obj").read_bytes())
    (outside / "inner").mkdir()
    (outside / "inner" / "hidden.yaml").write_text(OVERLAP)
    (scenes / "escape.yaml").symlink_to(outside / "secret.yaml")
    (scenes / "linked").symlink_to(outside / "inner", target_is_directory=True)
    mesh = OVERLAP.split("objects:")[0] + (
        "objects:\n  - {shape: {type: mesh, path: ../outside/house.obj}, material: s1}\n"
        "lights: [{type: ambient, intensity: 1}]\n")
    (scenes / "mesh-out.yaml").write_text(mesh)
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def make_lab(lab_dir):
    """``make_lab(overrides=TINY, targets=("scenes",))`` -> (session, TestClient) serving
    ``targets`` (default ``scenes/``) into ``out/``."""
    from starlette.testclient import TestClient

    from renderlab.lab.app import create_app
    from renderlab.lab.paths import SceneRoots
    from renderlab.lab.session import LabSession

    made = []

    def make(overrides=tuple(TINY), targets=("scenes",)):
        session = LabSession(SceneRoots([Path(t) for t in targets]), Path("out"), list(overrides),
                             reference_roots=[Path("references")])
        made.append(session)
        return session, TestClient(create_app(session), base_url="http://127.0.0.1")

    yield make
    for s in made:
        s.worker.stop()
