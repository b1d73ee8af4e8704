"""A lab job's memory estimate counts the explain figures drawn after its render
(renderlab/plan.py: ``explain_memory``, renderlab/lab/session.py): a job whose render fits
but whose figures would not is refused up front, in the render's one line; a large job's
figures are drawn from a render at most 1024 pixels a side."""

from __future__ import annotations

import json

import renderlab
import renderlab.lab.session as session_module
import renderlab.plan
from renderlab.lab.session import EXPLAIN_MAX_SIDE, explain_scene
from renderlab.plan import explain_memory, make_plan
from tests.lab.test_lab_app import _wait

OVERLAP = "scenes/overlap.yaml"


def _post(client, values):
    response = client.post("/api/render", json={"scene": OVERLAP, "values": values})
    assert response.status_code == 202, response.text
    return response.json()["job"]


def test_a_job_whose_figures_would_not_fit_is_refused_up_front(make_lab, monkeypatch):
    session, client = make_lab()
    size = {"image.width": "1024", "image.height": "768"}
    scene = renderlab.load_scene("scenes/overlap.yaml", [f"{k}={v}" for k, v in size.items()])
    render, figures = make_plan(scene).memory.bytes, explain_memory(explain_scene(scene))
    assert figures > 2 * render            # the stand-in reference's 16 samples, the figures
    free = int((render + figures) / 2 / renderlab.plan.MEMORY_HEADROOM)
    monkeypatch.setattr(renderlab.plan, "available_memory", lambda: (free, "available memory"))

    state = _wait(session, _post(client, size))
    assert state["status"] == "failed", state
    (line,) = state["error"]
    assert line.startswith("image.width x image.height x render.samples: the render needs "
                           f"about {figures / 1e9:.2f} GB of memory (1024x768, 1 sample(s)")
    assert "lower render.samples or the image size" in line
    assert session.history == [] and not session.job_dir(state["id"]).exists()

    monkeypatch.setattr(session_module, "explain_api", lambda: None)    # no figures: it fits
    state = _wait(session, _post(client, size))
    assert state["status"] == "done", state["error"]
    assert state["result"]["explain"]["status"] == "not available"


def test_a_large_job_draws_its_figures_from_a_smaller_render(make_lab):
    session, client = make_lab()
    state = _wait(session, _post(client, {"image.width": "2400", "image.height": "1800"}))
    assert state["status"] == "done", state["error"]
    explained = state["result"]["explain"]
    assert explained["status"] == "done" and explained["figures"]
    assert explained["note"].startswith(f"figures drawn from a {EXPLAIN_MAX_SIDE}x768 render")
    doc = json.loads((session.job_dir(state["id"]) / "explain" / "explain.json").read_text())
    assert doc["image"] == [EXPLAIN_MAX_SIDE, 768]
    assert state["result"]["width"] == 2400          # the render itself is the job's size
