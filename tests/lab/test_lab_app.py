"""The lab page's app through Starlette's TestClient: the scene list, a form derived from the
schema and the registries, the CLI's own error lines tied to their controls, refused paths,
supersession, and no file written outside the output folder.

The truths come from elsewhere: the schema's model fields and the registries (a toy method
registered here), the ``renderlab`` command's stderr for the same overrides, the file
system before and after.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.cli import main
from renderlab.config.schema import Material, PointLight, RenderSettings
from renderlab.raster.samples import SUPPORTED_SAMPLES
from renderlab.registry import SHADING, VISIBILITY, Method, MethodOptions
from tests.helpers import ROOT
from tests.lab.conftest import TINY

OVERLAP = "scenes/overlap.yaml"


def _wait(session, job: int, timeout: float = 120.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        state = session.worker.state(job)
        if state["status"] in ("done", "failed", "superseded"):
            return state
        time.sleep(0.02)
    raise AssertionError(f"job {job} still {session.worker.state(job)['status']}")


def _post(client, values, scene=OVERLAP, what="render"):
    return client.post(f"/api/{what}", json={"scene": scene, "values": values})


# --------------------------------------------------------------------------- scenes, form
def test_scene_list_is_the_folder_without_links_pointing_out(make_lab):
    _, client = make_lab()
    r = client.get("/api/scenes")
    assert r.status_code == 200
    # the folder's own scene files: not its sub-folder's, not a symlink pointing out
    assert r.json()["scenes"] == ["scenes/mesh-out.yaml", "scenes/overlap.yaml"]
    r = client.get("/api/form", params={"scene": "scenes/sub/sweep.yaml"})
    assert r.status_code == 404 and "sub-folder" in r.json()["error"]
    # a sub-folder given itself is served, under its own name
    _, client = make_lab(targets=("scenes", "scenes/sub"))
    assert client.get("/api/scenes").json()["scenes"] == [
        "scenes/mesh-out.yaml", "scenes/overlap.yaml", "sub/sweep.yaml"]


def test_configs_lists_its_own_scenes_and_no_benchmark(lab_dir):
    """``renderlab lab configs/``: the examples of configs/ itself, none of configs/bench/
    (the 1M-triangle sphere) nor of another sub-folder; configs/bench/ given itself is
    served. The truth is the file system."""
    from renderlab.lab.paths import SceneRoots

    configs = ROOT / "configs"
    bench = sorted(p.name for p in (configs / "bench").glob("*.yaml"))
    assert "sphere-1m.yaml" in bench                       # what the rule is about
    listed = SceneRoots([configs]).scenes()
    assert listed == [f"configs/{p.name}" for p in sorted(configs.glob("*.yaml"))]
    assert not [s for s in listed if s.startswith("configs/bench/") or
                s.split("/", 1)[1] in bench]
    assert all(s.count("/") == 1 for s in listed)
    both = SceneRoots([configs, configs / "bench"]).scenes()
    assert [s for s in both if s.startswith("bench/")] == [f"bench/{n}" for n in bench]
    with pytest.raises(Exception, match="sub-folder"):
        SceneRoots([configs]).resolve("configs/bench/sphere-1m.yaml")


def test_the_page_loads_nothing_from_elsewhere(make_lab):
    import re

    _, client = make_lab()
    page = client.get("/")
    assert page.status_code == 200 and "default-src 'self'" in \
        page.headers["content-security-policy"]
    csp = page.headers["content-security-policy"]
    assert "'unsafe-inline'" not in csp
    # so no inline handler nor inline script: its own policy would block them
    assert not re.findall(r"<[^>]*\son[a-z]+\s*=", page.text, re.I)
    assert not re.findall(r"<script(?![^>]*\ssrc=)[^>]*>", page.text, re.I)
    assert "javascript:" not in page.text
    scripts = re.findall(r"<script\s+src=\"([^\"]+)\"", page.text)
    assert scripts == ["/static/plot.js", "/static/lab.js"]
    files = [client.get(u) for u in scripts + ["/static/lab.css"]]
    assert [f.status_code for f in files] == [200, 200, 200]
    for text in [page.text] + [f.text for f in files]:
        urls = set(re.findall(r"[a-z]+://[^\s\"'`)]+", text))
        assert urls <= {"http://www.w3.org/2000/svg"}, urls      # a namespace, not a fetch
    assert client.get("/static/../app.py").status_code == 404


class ToyOptions(MethodOptions):
    tiles: int = 16


@pytest.fixture
def toys():
    VISIBILITY.register(Method("toy_vis", "visibility", VISIBILITY["zbuffer"].run,
                               "toy visibility: registered by the lab test", options=ToyOptions))
    SHADING.register(Method("toy_shade", "shading", SHADING["flat"].run,
                            "toy shading: registered by the lab test"))
    yield
    VISIBILITY.unregister("toy_vis")
    SHADING.unregister("toy_shade")


def _controls(client, scene=OVERLAP) -> dict:
    r = client.get("/api/form", params={"scene": scene})
    assert r.status_code == 200, r.text
    return {c["path"]: c for c in r.json()["controls"]}


def test_form_follows_the_schema_and_a_method_registered_now(make_lab, toys):
    _, client = make_lab()
    controls = _controls(client)
    vis = controls["render.visibility"]
    assert vis["kind"] == "choice" and vis["value"] == "zbuffer"
    assert [c["value"] for c in vis["choices"]] == list(VISIBILITY.names())
    assert {"value": "toy_vis", "summary": "toy visibility: registered by the lab test"} \
        in vis["choices"]
    assert "toy_shade" in [c["value"] for c in controls["render.shading"]["choices"]]
    assert [c["value"] for c in controls["objects[0].shading"]["choices"]] == \
        [""] + list(SHADING.names())
    # the toy method's options block, shown while it is chosen
    tiles = controls["render.toy_vis.tiles"]
    assert tiles["method"] == "toy_vis" and tiles["kind"] == "int" and tiles["value"] == "16"
    # every simple field of the material model is a control, typed from the schema
    for name in Material.model_fields:
        assert f"materials.s1.{name}" in controls
    assert controls["materials.s1.kd"]["kind"] == "color"
    assert controls["materials.s1.kd"]["value"] == "[0.9, 0.2, 0.2]"
    assert controls["materials.s1.opacity"]["limits"] == ">= 0, <= 1"
    assert controls["render.samples"]["value"] == "1"
    assert controls["image.width"]["kind"] == "int"                # bounds only: a number
    assert {p.split(".")[1] for p in controls if p.startswith("render.")} >= \
        {n for n in RenderSettings.model_fields if n != "depth_cue"}
    assert controls["image.width"]["value"] == "48"           # the lab's own overrides
    assert controls["lights[1].direction"]["kind"] == "vec3"
    # and the registry is read per request: gone once unregistered
    VISIBILITY.unregister("toy_vis")
    assert "toy_vis" not in [c["value"] for c in
                             _controls(client)["render.visibility"]["choices"]]


def test_samples_offers_exactly_the_values_the_loader_accepts(make_lab):
    """The schema says ``>= 1, <= 64`` but accepts only the supported sample counts: the
    control offers exactly the values the loader accepts (asked value by value here) and
    its hint lists them."""
    from renderlab.errors import SceneError

    _, client = make_lab()
    samples = _controls(client)["render.samples"]
    accepted = []
    for v in range(0, 66):
        try:
            renderlab.load_scene(OVERLAP, [f"render.samples={v}"])
        except SceneError:
            continue
        accepted.append(str(v))
    assert 2 < len(accepted) < 64                          # narrower than the bounds
    assert samples["kind"] == "choice"
    assert [c["value"] for c in samples["choices"]] == accepted
    assert samples["limits"] == "one of " + ", ".join(accepted)
    # and these are the sample patterns the rasteriser has, not a copy of them
    assert accepted == [str(n) for n in SUPPORTED_SAMPLES]
    assert "<=" not in samples["limits"] and ">=" not in samples["limits"]
    assert samples["value"] in accepted


def test_a_point_light_gets_its_model_fields(make_lab, lab_dir):
    text = (lab_dir / "scenes/overlap.yaml").read_text().replace(
        "- {type: directional, direction: [0, 0, -1], intensity: 0.8}",
        "- {type: point, position: [0, 1, 5], intensity: 2}")
    (lab_dir / "scenes/point.yaml").write_text(text)
    _, client = make_lab()
    controls = _controls(client, "scenes/point.yaml")
    got = {p.split(".", 1)[1] for p in controls if p.startswith("lights[1].")}
    assert got == set(PointLight.model_fields) - {"type"}
    assert controls["lights[1].position"]["value"] == "[0.0, 1.0, 5.0]"


def test_a_render_through_the_page_equals_renderlab_render(make_lab):
    session, client = make_lab()
    r = _post(client, {"render.visibility": "backface_only", "materials.s2.kd": "[0, 1, 0]"})
    assert r.status_code == 202, r.text
    state = _wait(session, r.json()["job"])
    assert state["status"] == "done", state
    res = state["result"]
    assert res["plan"]["visibility_run"] == "backface_only"
    png = client.get(res["image"])
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    from io import BytesIO

    from PIL import Image

    from renderlab.io.images import srgb8

    got = np.asarray(Image.open(BytesIO(png.content)).convert("RGB"))
    truth = renderlab.render(renderlab.load_scene(OVERLAP, TINY + [
        "render.visibility=backface_only", "materials.s2.kd=[0, 1, 0]"]))
    assert np.array_equal(got, srgb8(truth.image))
    assert res["reference"]["status"] == "missing" and res["metrics"] is None
    from renderlab.lab.session import explain_api

    if explain_api() is None:
        assert res["explain"] == {"status": "not available", "message": "figures not available"}
    else:                               # the chosen method's figures, each one served
        from renderlab.explain import figures_for

        assert res["explain"]["status"] == "done", res["explain"]
        assert set(res["explain"]["figures"]) == set(figures_for("backface_only"))
        for url in res["explain"]["figures"].values():
            assert client.get(url).status_code == 200


def test_without_the_explain_package_the_page_says_so(make_lab, monkeypatch):
    import renderlab.lab.session as session_module

    monkeypatch.setattr(session_module, "explain_api", lambda: None)
    session, client = make_lab()
    assert client.get("/api/form", params={"scene": OVERLAP}).json()["explain_available"] is False
    state = _wait(session, _post(client, {}).json()["job"])
    assert state["status"] == "done"
    assert state["result"]["explain"]["message"] == "figures not available"


# --------------------------------------------------------------------------- errors
@pytest.mark.parametrize("control, text, field", [
    ("materials.s1.kd", "[-1, 0.2, 0.2]", "materials.s1.kd[0]"),
    ("image.width", "abc", "image.width"),
    ("render.samples", "3", "render.samples"),
])
def test_a_bad_value_gets_the_cli_line_next_to_its_control(make_lab, capsys, control, text,
                                                           field):
    _, client = make_lab()
    r = _post(client, {control: text})
    assert r.status_code == 422
    errors = r.json()["errors"]
    assert len(errors) == 1 and errors[0]["control"] == control
    assert f"override '{control}={text}': {field}: " in errors[0]["line"]
    capsys.readouterr()
    assert main(["render", OVERLAP, *TINY, f"{control}={text}", "--out", "cli-out"]) == 1
    assert capsys.readouterr().err.strip() == "renderlab: error: " + errors[0]["line"]


def test_a_path_that_is_no_control_is_refused(make_lab):
    _, client = make_lab()
    assert _post(client, {"output.formats": "[png]"}).status_code == 400
    assert _post(client, {"render.visibility": 3}).status_code == 400


def test_a_mesh_outside_the_folders_is_refused_at_its_field(make_lab):
    _, client = make_lab()
    r = client.get("/api/form", params={"scene": "scenes/mesh-out.yaml"})
    assert r.status_code == 422
    (err,) = r.json()["errors"]
    assert "objects[0].shape.path" in err["line"] and "outside the folders" in err["line"]


def test_a_sweep_shows_its_base_scene(make_lab):
    session, client = make_lab(targets=("scenes/sub",))
    form = client.get("/api/form", params={"scene": "sub/sweep.yaml"}).json()
    assert "sweep" in form["notes"][0]
    r = _post(client, {}, scene="sub/sweep.yaml")
    assert r.status_code == 202 and _wait(session, r.json()["job"])["status"] == "done"
    (point,) = client.get("/api/history").json()["points"]
    assert point["choices"] == []                       # the lab's sweep=null is no choice


# --------------------------------------------------------------------------- paths
@pytest.mark.parametrize("scene, status", [
    ("scenes/../outside/secret.yaml", 403),
    ("../outside/secret.yaml", 403),
    ("scenes/sub/../../outside/secret.yaml", 403),
    ("/etc/passwd", 403),
    ("scenes/escape.yaml", 403),              # a symlink pointing out
    ("scenes/linked/hidden.yaml", 403),       # inside a symlinked folder pointing out
    ("outside/secret.yaml", 404),             # not a served folder
    ("scenes/missing.yaml", 404),
])
def test_paths_that_leave_the_folders_are_refused(make_lab, scene, status):
    _, client = make_lab()
    for r in (client.get("/api/scene-file", params={"scene": scene}),
              client.get("/api/form", params={"scene": scene}),
              _post(client, {}, scene=scene)):
        assert r.status_code == status, (scene, r.text)
        assert "SECRET" not in r.text


def test_output_files_stay_confined_and_hosts_are_checked(make_lab, lab_dir):
    _, client = make_lab()
    assert client.get("/api/scene-file", params={"scene": OVERLAP}).text.startswith("image:")
    for url in ("/out/%2e%2e/outside/secret.yaml", "/out/..%2Foutside%2Fsecret.yaml"):
        r = client.get(url)
        assert 400 <= r.status_code < 500 and "SECRET" not in r.text
    (lab_dir / "out" / "peek").symlink_to(lab_dir / "outside")
    assert client.get("/out/peek/secret.yaml").status_code == 403
    assert client.get("/api/scenes", headers={"Host": "evil.example"}).status_code == 400
    r = client.post("/api/render", content='{"scene": "scenes/overlap.yaml"}',
                    headers={"Content-Type": "text/plain"})
    assert r.status_code == 415
    r = client.post("/api/render", json={"scene": OVERLAP, "values": {}},
                    headers={"Origin": "http://evil.example"})
    assert r.status_code == 403


def test_the_port_is_loopback_only_and_a_taken_one_is_one_line():
    from renderlab.errors import RenderlabError
    from renderlab.lab.command import bind_loopback

    sock = bind_loopback(0)
    try:
        host, port = sock.getsockname()
        assert host == "127.0.0.1"
        with pytest.raises(RenderlabError, match=f"--port {port}: cannot listen"):
            bind_loopback(port)
    finally:
        sock.close()


# --------------------------------------------------------------------------- the worker
def test_a_newer_request_supersedes_one_still_running(make_lab):
    session, client = make_lab()
    release, started = threading.Event(), threading.Event()
    real = session.worker.run

    def slow_first(job, ctx):
        if ctx.id == 1:
            started.set()
            assert release.wait(30)
        real(job, ctx)

    session.worker.run = slow_first
    first = _post(client, {"render.visibility": "backface_only"}).json()["job"]
    assert started.wait(30)
    assert session.worker.state(first)["status"] == "running"
    second = _post(client, {"render.visibility": "zbuffer"}).json()["job"]
    assert session.worker.state(first)["status"] == "superseded"
    release.set()                     # the first now renders to the end, and is discarded
    assert session.worker.wait_idle(120)
    old, new = client.get(f"/api/job/{first}").json(), client.get(f"/api/job/{second}").json()
    assert old["status"] == "superseded" and old["result"] is None
    assert new["status"] == "done" and new["result"]["plan"]["visibility_run"] == "zbuffer"
    assert [p["job"] for p in client.get("/api/history").json()["points"]] == [second]
    assert not session.job_dir(first).exists()


def test_nothing_is_written_outside_the_output_folder(make_lab, lab_dir):
    def snapshot():
        out = {}
        for dirpath, dirs, files in os.walk(lab_dir):
            for name in files + dirs:
                p = Path(dirpath) / name
                st = p.lstat()
                out[p.relative_to(lab_dir)] = (st.st_mtime_ns, st.st_size)
        return out

    session, client = make_lab(TINY[:0] + ["image.width=24", "image.height=18",
                                           "reference.spp=4"])
    before = snapshot()
    for values in ({"render.visibility": "scanline"}, {"render.shading": "gouraud"}):
        assert _wait(session, _post(client, values).json()["job"])["status"] == "done"
    r = _post(client, {"render.shading": "phong"}, what="reference")
    assert r.status_code == 202
    state = _wait(session, r.json()["job"], timeout=300)
    assert state["status"] == "done", state
    res = state["result"]
    assert res["reference"]["status"] == "cached" and res["metrics"]
    assert client.get(res["error_map"]).status_code == 200
    assert client.get(res["reference"]["image"]).status_code == 200
    points = client.get("/api/history").json()["points"]
    assert points[-1]["rmse"] == pytest.approx(dict(res["metrics"])["rmse"])
    after = snapshot()
    changed = {p for p in after if before.get(p) != after[p]} | (set(before) - set(after))
    assert changed and all(p.parts[0] == "out" for p in changed), sorted(changed)
    assert not any(".rl-tmp-" in p.name for p in after)
    # the reference went into the lab's own cache, and the next render finds it there
    assert any((lab_dir / "out/references").iterdir())
    again = _wait(session, _post(client, {"render.shading": "flat"}).json()["job"])
    assert again["result"]["reference"]["status"] == "cached"


# --------------------------------------------------------------------------- the plot
def test_the_plot_groups_warm_medians_by_scene_and_method(make_lab, lab_dir, monkeypatch):
    """Each point's time is the warm median of ``renderlab.pipeline.time_render`` (the lab's
    own call to it is watched here), never the untimed first call, which is made slow
    on purpose so that it cannot pass for a warm one; the points are grouped by scene,
    then by method (visibility + shading), the other overrides listed as choices."""
    import renderlab.lab.session as session_module
    import renderlab.pipeline
    import renderlab.timing

    (lab_dir / "scenes/other.yaml").write_text((lab_dir / OVERLAP).read_text())
    monkeypatch.setattr(session_module, "explain_api", lambda: None)   # its renders aside
    real_time_render, real_render = renderlab.pipeline.time_render, renderlab.pipeline.render
    seen, first = [], [False]

    def slow_first_render(*args, **kwargs):
        if first[0]:
            first[0] = False
            time.sleep(0.2)
        return real_render(*args, **kwargs)

    def watched(scene, repeat=renderlab.timing.DEFAULT_REPEAT, **kwargs):
        first[0] = True
        result, timing = real_time_render(scene, repeat=repeat, **kwargs)
        seen.append(timing)
        return result, timing

    monkeypatch.setattr(renderlab.pipeline, "render", slow_first_render)
    monkeypatch.setattr(renderlab.pipeline, "time_render", watched)
    session, client = make_lab()
    asked = [(OVERLAP, {}), (OVERLAP, {"render.visibility": "backface_only"}),
             (OVERLAP, {"materials.s2.kd": "[0, 1, 0]"}),
             ("scenes/other.yaml", {"render.visibility": "backface_only",
                                    "render.samples": "4"})]
    results = []
    for scene, values in asked:
        state = _wait(session, _post(client, values, scene=scene).json()["job"])
        assert state["status"] == "done", state
        results.append(state["result"])
    assert len(seen) == len(asked)
    body = client.get("/api/history").json()
    plot = body["plot"]
    assert plot["repeat"] == session_module.LAB_REPEAT
    assert f"median of {session_module.LAB_REPEAT} warm renders" in plot["x"]
    assert plot["y"] == "RMSE against the reference"

    def method(values):
        scene = renderlab.load_scene(OVERLAP, TINY + [f"{k}={v}" for k, v in values.items()])
        plan = renderlab.render(scene).plan
        return f"{plan.visibility_run} + {'/'.join(plan.shading_methods)}"

    assert [g["scene"] for g in plot["scenes"]] == [OVERLAP, "scenes/other.yaml"]
    ours, other = plot["scenes"]
    assert [(m["method"], [p["job"] for p in m["points"]]) for m in ours["methods"]] == [
        (method({}), [1, 3]), (method({"render.visibility": "backface_only"}), [2])]
    assert [(m["method"], [p["job"] for p in m["points"]]) for m in other["methods"]] == [
        (method({"render.visibility": "backface_only"}), [4])]
    assert (ours["plotted"], ours["unplotted"]) == (0, 3)     # no reference: no RMSE
    points = {p["job"]: p for g in plot["scenes"] for m in g["methods"] for p in m["points"]}
    assert sorted(points) == [p["job"] for p in body["points"]] == [1, 2, 3, 4]
    assert points[1]["choices"] == [] and points[2]["choices"] == []
    assert points[3]["choices"] == ["materials.s2.kd=[0, 1, 0]"]
    assert points[4]["choices"] == ["render.samples=4"]
    plotted = [p["seconds"] for p in points.values()]
    for k, timing in enumerate(seen, start=1):
        p, res = points[k], results[k - 1]
        assert timing.render.n == session_module.LAB_REPEAT
        # the point's time is its timing's warm median, and so is the render's own figure
        assert p["seconds"] == timing.render.median == res["seconds"]
        assert p["timing"]["render"]["median_s"] == pytest.approx(timing.render.median,
                                                                  abs=1e-9)
        assert (p["min_seconds"], p["max_seconds"], p["n"]) == \
            (timing.render.min, timing.render.max, timing.render.n)
        # the first call (slowed by the sleep) is kept apart, never a plotted time
        assert timing.first_s >= 0.2 and res["first_seconds"] == timing.first_s
        assert timing.first_s not in plotted and timing.first_s not in timing.render.samples
        assert p["timing"]["first_s"] == pytest.approx(timing.first_s, abs=1e-9)
