"""front_facing (one compiled pass) decides every face exactly as the two-step test.

The two-step test is ``V.N`` and ``|V| |N|`` from :func:`view_dot_normal`, then
``not (V.N > TOL.edge_on * |V| |N|)``; the mesh mixes front, back, degenerate (zero
normal) and nearly edge-on faces, seen in perspective and orthographically, on one
thread and on all.
"""

import numpy as np
import pytest

from renderlab import _threads
from renderlab.tolerances import TOL
from renderlab.visibility.backface import front_facing, view_dot_normal
from tests.helpers import look_at, mesh


def _soup(seed=3):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(300, 3))
    f = rng.integers(0, 300, (500, 3))
    f[:5, 1] = f[:5, 0]                              # degenerate: zero face normal
    # nearly edge-on to the eye at (0, 0, 6): triangles in planes through the eye
    t = rng.normal(size=(40, 2))
    edge = np.column_stack([t[:, 0], t[:, 1] * 1e-12, 6.0 - np.abs(t[:, 1]) - 1.0])
    v = np.concatenate([v, edge, [[0, 0, 6.0]] * 1])
    g_faces = np.concatenate([f, 300 + np.arange(39).reshape(-1, 3)[:13]])
    return mesh(v, g_faces)


@pytest.mark.parametrize("parallel", [False, True], ids=["one thread", "all threads"])
@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_front_facing_equals_the_two_step_test(kind, parallel, monkeypatch):
    monkeypatch.setattr(_threads, "PARALLEL_MIN", 0 if parallel else 10**12)
    g = _soup()
    cam = look_at((0, 0, 6), (0.1, 0.2, 0), kind=kind)
    vn = view_dot_normal(g, cam)
    want = ~(vn[:, 0] > TOL.edge_on * vn[:, 1])
    got = front_facing(g, cam)
    assert got.dtype == np.bool_ and np.array_equal(got, want)
    assert 0 < got.sum() < len(got)                  # both verdicts occur
