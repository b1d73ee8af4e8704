"""``renderlab explain`` counts its figures in the memory check: a scene whose render fits
but whose figures (``renderlab.plan.explain_memory``) would not is refused up front, in the
render's one line, and writes nothing."""

from __future__ import annotations

import pytest

import renderlab
import renderlab.plan
from renderlab.errors import RenderlabError
from renderlab.explain import explain
from renderlab.plan import explain_memory, make_plan


def test_explain_refuses_figures_that_would_not_fit(monkeypatch, tmp_path):
    scene = renderlab.load_scene("configs/depth-cue-row.yaml",
                                 ["image.width=640", "image.height=480"])
    render, figures = make_plan(scene).memory.bytes, explain_memory(scene)
    assert figures > render
    free = int((render + figures) / 2 / renderlab.plan.MEMORY_HEADROOM)   # the render fits
    monkeypatch.setattr(renderlab.plan, "available_memory", lambda: (free, "available memory"))
    with pytest.raises(RenderlabError, match=f"about {figures / 1e9:.2f} GB of memory"):
        explain(scene, tmp_path / "explain")
    assert not (tmp_path / "explain").exists()
