"""The lab page in a real browser: headless Chromium (Debian's, through Playwright) against
the lab served on a free loopback port.

It loads the page, switches the visibility method from the depth buffer to back-face
detection alone and reads the new image's pixels as the browser decoded them: each equals
``renderlab.render`` of the same overrides, and the two differ exactly on the squares'
overlap (closed form, ``conftest.overlap_mask``), where the painter-less method shows the
farther S2. In between it renders the Mitsuba reference (a tiny one), so the two methods'
renders are points of the scene's time-against-error plot: log axes (the tick positions
checked against the logarithm of their values, each point's position against its time
and RMSE from the API), a legend naming the methods, a hover title and a table row per
point. The samples control offers exactly the values the loader accepts. No console
error and no Content-Security-Policy violation happens on load, on the renders, or on a
form submission. Then an invalid value shows the CLI's error line at its control, a second
scene gets a plot of its own (each plot's points from its own scene only), nothing on the
console mentions the Content Security Policy or a refusal, and a path with ``..`` is
refused with 403.

Skipped only when ``/usr/bin/chromium`` is missing and RENDERLAB_REQUIRE_BROWSER is unset
(``.ci/run`` installs chromium and sets it, so there this fails instead).
"""

from __future__ import annotations

import json
import os
import threading
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.lab.session import explain_api
from tests.lab.conftest import TINY, overlap_mask

CHROMIUM = "/usr/bin/chromium"
#: A small, quick reference (only the plot's RMSE needs one).
REFERENCE = ["reference.spp=4"]
#: Recorded before any page script runs: CSP violations as the page's document sees them.
_WATCH_CSP = """
window.__csp = [];
document.addEventListener("securitypolicyviolation",
  (e) => window.__csp.push(e.violatedDirective + " " + (e.blockedURI || "inline")));
"""
#: A scene's plot: each grid line's (value, pixel) of an axis, the tick labels' values, and
#: each point's marker centre.
_AXES = """(scene) => {
  const svg = document.querySelector(`.plot[data-scene="${scene}"] svg.plot-svg`);
  const ticks = (cls, attr) => [...svg.querySelectorAll('line.' + cls)].map(
    (t) => [+t.dataset.value, +t.getAttribute(attr)]);
  const labels = (cls) => [...svg.querySelectorAll('text.' + cls)].map((t) => +t.dataset.value);
  const pts = [...svg.querySelectorAll('g.point')].map((g) => {
    const b = g.querySelector('.marker').getBBox();
    return [+g.dataset.job, g.dataset.method, b.x + b.width / 2, b.y + b.height / 2,
            g.querySelector('title').textContent];
  });
  return {x: ticks('grid-x', 'x1'), y: ticks('grid-y', 'y1'), points: pts,
          xlabels: labels('tick-x'), ylabels: labels('tick-y'),
          scene: svg.dataset.scene, xscale: svg.dataset.xscale, yscale: svg.dataset.yscale,
          xlabel: svg.querySelector('.x-label').textContent,
          ylabel: svg.querySelector('.y-label').textContent};
}"""
#: Console text of a CSP refusal (Chromium: "Refused to ... because it violates the
#: following Content Security Policy directive").
_CSP_WORDS = ("content security policy", "content-security-policy", "refused")
OVERLAP_PLOT = '.plot[data-scene="scenes/overlap.yaml"]'
OTHER = "scenes/other.yaml"
_PIXELS = """(sel) => {
  const img = document.querySelector(sel);
  const c = document.createElement("canvas");
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const g = c.getContext("2d");
  g.drawImage(img, 0, 0);
  return [c.width, c.height, Array.from(g.getImageData(0, 0, c.width, c.height).data)];
}"""


@pytest.fixture
def served(lab_dir):
    """The lab on 127.0.0.1:<free port> in a thread; yields its URL."""
    import uvicorn

    from renderlab.lab.command import bind_loopback, make_app

    app = make_app([Path("scenes")], Path("out"), TINY + REFERENCE)
    sock = bind_loopback(0)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="off"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{sock.getsockname()[1]}/"
    server.should_exit = True
    thread.join(10)
    app.state.session.worker.stop()
    sock.close()


def _pixels(page, selector: str) -> np.ndarray:
    w, h, data = page.evaluate(_PIXELS, selector)
    return np.asarray(data, np.uint8).reshape(h, w, 4)[..., :3]


def _truth(method: str) -> np.ndarray:
    from renderlab.io.images import srgb8

    scene = renderlab.load_scene("scenes/overlap.yaml", TINY + [f"render.visibility={method}"])
    return srgb8(renderlab.render(scene).image)


def _log_axis(ticks):
    """(pixel of log10 = 0, pixels per decade) fitted to the ticks, asserting they lie on
    a log scale: the pixel an affine function of the value's logarithm, not of the value."""
    values = np.array([v for v, _ in ticks])
    pixels = np.array([x for _, x in ticks])
    assert len(values) >= 2 and (values > 0).all()
    slope, offset = np.polyfit(np.log10(values), pixels, 1)
    assert np.abs(offset + slope * np.log10(values) - pixels).max() < 0.6, ticks
    if len(values) >= 3:               # three ticks tell a log axis from a linear one
        lin = np.polyfit(values, pixels, 1)
        assert np.abs(np.polyval(lin, values) - pixels).max() > 2, ticks
    return offset, slope


def _method(values: dict) -> str:
    scene = renderlab.load_scene("scenes/overlap.yaml",
                                 TINY + [f"{k}={v}" for k, v in values.items()])
    plan = renderlab.render(scene).plan
    return f"{plan.visibility_run} + {'/'.join(plan.shading_methods)}"


def _accepted_samples() -> list:
    from renderlab.errors import SceneError

    out = []
    for v in range(0, 66):
        try:
            renderlab.load_scene("scenes/overlap.yaml", TINY + [f"render.samples={v}"])
        except SceneError:
            continue
        out.append(str(v))
    return out


def test_the_lab_page_in_headless_chromium(served):
    if not os.path.exists(CHROMIUM):
        if os.environ.get("RENDERLAB_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{CHROMIUM} missing and RENDERLAB_REQUIRE_BROWSER=1")
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium); "
                    "set RENDERLAB_REQUIRE_BROWSER=1 to make this a failure")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True)
        try:
            page = browser.new_page()
            errors, console = [], []
            page.on("console", lambda m: console.append(f"console {m.type}: {m.text}"))
            page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}")
                    if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
            page.add_init_script(_WATCH_CSP)
            Path(OTHER).write_text(Path("scenes/overlap.yaml").read_text())
            page.goto(served + "?scene=scenes/overlap.yaml")
            done = '#render-img[data-complete="1"][data-visibility="{}"]'
            page.wait_for_selector(done.format("zbuffer"), timeout=60_000)
            zbuffer = _pixels(page, "#render-img")
            page.wait_for_function("() => document.querySelector('#state').textContent"
                                   ".includes('job 1: done')", timeout=60_000)
            # the samples control: exactly the values accepted, its hint listing them
            accepted = _accepted_samples()
            assert 2 < len(accepted) < 64
            assert page.eval_on_selector_all('select[name="render.samples"] option',
                                             "os => os.map(o => o.value)") == accepted
            assert page.inner_text('.control[data-path="render.samples"] .hint') == \
                "one of " + ", ".join(accepted)
            # a form submission (Enter in a field) is handled by lab.js, not inline
            page.evaluate("() => document.getElementById('form').requestSubmit()")
            if explain_api() is None:
                assert page.inner_text("#figures") == "figures not available"
            else:                         # the depth buffer's figures, drawn from the run
                from renderlab.explain import figures_for

                names = page.eval_on_selector_all("#figures img", "els => els.map(e => e.alt)")
                assert sorted(names) == sorted(figures_for("zbuffer"))

            # the reference (Mitsuba, tiny), then the render again: a first plotted point
            page.click("#reference-btn")
            page.wait_for_function("() => document.querySelector('#state').textContent"
                                   ".includes('job 2: done')", timeout=300_000)
            page.wait_for_function(f"() => document.querySelector('{OVERLAP_PLOT} svg')"
                                   "?.dataset.points === '1'", timeout=30_000)

            page.select_option('select[name="render.visibility"]', "backface_only")
            page.wait_for_selector(done.format("backface_only"), timeout=60_000)
            backface = _pixels(page, "#render-img")
            # the history is redrawn once the job is done (figures too): the lab is idle
            page.wait_for_function(f"() => document.querySelector('{OVERLAP_PLOT} svg')"
                                   ".dataset.points === '2'", timeout=60_000)
            assert "1 render(s) without a reference" in \
                page.inner_text(f"{OVERLAP_PLOT} .plot-note")
            assert np.array_equal(zbuffer, _truth("zbuffer"))
            assert np.array_equal(backface, _truth("backface_only"))
            differ = (zbuffer != backface).any(-1)
            overlap = overlap_mask(48, 36)
            assert overlap.sum() > 50 and np.array_equal(differ, overlap)
            # nearer S1 (red) in the depth buffer, the later-drawn S2 (blue) without one
            assert (zbuffer[overlap, 0] > zbuffer[overlap, 2]).all()
            assert (backface[overlap, 2] > backface[overlap, 0]).all()
            assert "backface_only" in page.inner_text("#render-cap")
            assert "first render (cold)" in page.inner_text("#render-cap")

            # ---- the plot of this scene: log-log, a legend, titles, a table row per point
            with urllib.request.urlopen(served + "api/history", timeout=30) as r:
                plot = json.loads(r.read())["plot"]
            (group,) = plot["scenes"]
            api = {p["job"]: p for m in group["methods"] for p in m["points"]}
            assert sorted(api) == [1, 2, 3]
            methods = [_method({}), _method({"render.visibility": "backface_only"})]
            assert page.locator("svg.plot-svg").count() == 1       # one scene rendered so far
            axes = page.evaluate(_AXES, "scenes/overlap.yaml")
            assert axes["scene"] == "scenes/overlap.yaml"
            assert (axes["xscale"], axes["yscale"]) == ("log", "log")
            assert "render time (ms)" in axes["xlabel"]
            assert f"median of {plot['repeat']} warm renders" in axes["xlabel"]
            assert "RMSE against the reference" in axes["ylabel"]
            assert [v for v, _ in axes["x"]] == axes["xlabels"]   # each grid line labelled
            assert [v for v, _ in axes["y"]] == axes["ylabels"]
            x0, xs = _log_axis(axes["x"])
            y0, ys = _log_axis(axes["y"])
            assert xs > 0 > ys                          # time grows rightwards, RMSE up
            assert sorted(j for j, *_ in axes["points"]) == [2, 3]   # the ones with RMSE
            for job, method, cx, cy, title in axes["points"]:
                p = api[job]
                assert method == p["method"] and p["rmse"] is not None
                # at its warm median (not the cold first render) and its RMSE, on log axes
                assert abs(cx - (x0 + xs * np.log10(p["seconds"] * 1e3))) < 1.0
                assert abs(cy - (y0 + ys * np.log10(p["rmse"]))) < 1.0
                assert p["seconds"] == p["timing"]["render"]["median_s"] or \
                    abs(p["seconds"] - p["timing"]["render"]["median_s"]) < 1e-9
                assert title.startswith(f"job {job}: {method}") and "RMSE" in title
                assert "warm renders" in title
            assert {m for _, m, *_ in axes["points"]} == set(methods)
            legend = page.eval_on_selector_all(f"{OVERLAP_PLOT} .legend li .legend-name",
                                               "els => els.map(e => e.textContent)")
            assert legend == methods
            markers = page.eval_on_selector_all(
                f"{OVERLAP_PLOT} .legend li .marker",
                "els => els.map(e => [e.dataset.marker, e.getAttribute('fill')])")
            assert len(set(map(tuple, markers))) == len(methods)  # one colour/marker each
            rows = page.eval_on_selector_all(
                f"{OVERLAP_PLOT} table.points tbody tr",
                "trs => trs.map(t => [+t.dataset.job, t.dataset.method,"
                " [...t.cells].map(c => c.textContent.trim())])")
            assert [r[0] for r in rows] == [1, 2, 3]
            for job, method, cells in rows:
                p = api[job]
                assert method == p["method"] and cells[1] == method
                median_ms = float(cells[3].split()[0])
                assert abs(median_ms - p["seconds"] * 1e3) <= 0.051   # shown to 3 decimals
                assert abs(float(cells[4]) - p["timing"]["first_s"] * 1e3) <= 0.051
            assert rows[0][2][5] == "no reference"
            page.hover(f'{OVERLAP_PLOT} g.point[data-job="3"]')
            assert "hot" in page.get_attribute(f'{OVERLAP_PLOT} tr[data-job="3"]', "class")
            # no console error and no CSP violation, on load, renders and a submission
            assert errors == [], errors
            assert page.evaluate("() => window.__csp") == []

            page.fill('input[name="materials.s1.shininess"]', "-5")
            page.dispatch_event('input[name="materials.s1.shininess"]', "change")
            slot = '.error[data-for="materials.s1.shininess"]'
            page.wait_for_function(f"() => document.querySelector('{slot}').textContent.length > 0",
                                   timeout=30_000)
            assert page.inner_text(slot) == (
                "renderlab: error: scenes/overlap.yaml: override 'materials.s1.shininess=-5': "
                "materials.s1.shininess: expected a number >= 0.0, found -5")
            assert "invalid" in page.get_attribute(
                '.control[data-path="materials.s1.shininess"]', "class")

            # another scene: a plot of its own, the first scene's points not in it
            page.select_option("#scene", OTHER)
            other_plot = f'.plot[data-scene="{OTHER}"]'
            page.wait_for_selector(f"{other_plot} table.points tbody tr", timeout=60_000)
            with urllib.request.urlopen(served + "api/history", timeout=30) as r:
                plot = json.loads(r.read())["plot"]
            assert [g["scene"] for g in plot["scenes"]] == ["scenes/overlap.yaml", OTHER]
            svgs = page.eval_on_selector_all("svg.plot-svg", "ss => ss.map(s => s.dataset.scene)")
            assert svgs == [OTHER, "scenes/overlap.yaml"]     # the viewed scene's first
            for group in plot["scenes"]:
                sel = f'.plot[data-scene="{group["scene"]}"]'
                jobs = sorted(p["job"] for m in group["methods"] for p in m["points"])
                assert page.eval_on_selector_all(f"{sel} table.points tbody tr",
                                                 "trs => trs.map(t => +t.dataset.job)") == jobs
                plotted = page.eval_on_selector_all(f"{sel} g.point",
                                                    "gs => gs.map(g => +g.dataset.job)")
                assert set(plotted) <= set(jobs)
            (other,) = [g for g in plot["scenes"] if g["scene"] == OTHER]
            assert other["unplotted"] == 1 and not page.locator(f"{other_plot} g.point").count()
            assert page.eval_on_selector_all(f"{other_plot} .legend li .legend-name",
                                             "els => els.map(e => e.textContent)") == [methods[0]]

            # nothing refused by the page's own Content-Security-Policy, start to end
            assert not [m for m in console if any(w in m.lower() for w in _CSP_WORDS)], console
            assert page.evaluate("() => window.__csp") == []
            # the one console error since: the 422 answer to the invalid value
            assert [e for e in errors if "status of 422" not in e] == [], errors

            refused = page.goto(served + "api/scene-file?scene=scenes/../outside/secret.yaml")
            assert refused.status == 403 and "SECRET" not in page.content()
            assert page.goto(served + "api/scene-file?scene=scenes/overlap.yaml").status == 200
        finally:
            browser.close()
