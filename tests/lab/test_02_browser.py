"""The lab page in a real browser: headless Chromium (Debian's, through Playwright) against
the lab served on a free loopback port.

It loads the page, switches the visibility method from the depth buffer to back-face
detection alone and reads the new image's pixels as the browser decoded them: each equals
``renderlab.render`` of the same overrides, and the two differ exactly on the squares'
overlap (closed form, ``conftest.overlap_mask``), where the painter-less method shows the
farther S2. Then an invalid value shows the CLI's error line at its control, and a path
with ``..`` is refused with 403.

Skipped only when ``/usr/bin/chromium`` is missing and RENDERLAB_REQUIRE_BROWSER is unset
(``.ci/run`` installs chromium and sets it, so there this fails instead).
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.lab.session import explain_api
from tests.lab.conftest import TINY, overlap_mask

CHROMIUM = "/usr/bin/chromium"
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

    app = make_app([Path("scenes")], Path("out"), TINY)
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
            page.goto(served + "?scene=scenes/overlap.yaml")
            done = '#render-img[data-complete="1"][data-visibility="{}"]'
            page.wait_for_selector(done.format("zbuffer"), timeout=60_000)
            zbuffer = _pixels(page, "#render-img")
            page.wait_for_function("() => document.querySelector('#state').textContent"
                                   ".includes(': done')", timeout=60_000)
            if explain_api() is None:
                assert page.inner_text("#figures") == "figures not available"
            else:                         # the depth buffer's figures, drawn from the run
                from renderlab.explain import figures_for

                names = page.eval_on_selector_all("#figures img", "els => els.map(e => e.alt)")
                assert sorted(names) == sorted(figures_for("zbuffer"))

            page.select_option('select[name="render.visibility"]', "backface_only")
            page.wait_for_selector(done.format("backface_only"), timeout=60_000)
            backface = _pixels(page, "#render-img")
            # the history is redrawn once the job is done (figures too): the lab is idle
            page.wait_for_function("() => document.querySelector('#plot-note').textContent"
                                   ".includes('2 render(s) without a reference')",
                                   timeout=60_000)
            assert np.array_equal(zbuffer, _truth("zbuffer"))
            assert np.array_equal(backface, _truth("backface_only"))
            differ = (zbuffer != backface).any(-1)
            overlap = overlap_mask(48, 36)
            assert overlap.sum() > 50 and np.array_equal(differ, overlap)
            # nearer S1 (red) in the depth buffer, the later-drawn S2 (blue) without one
            assert (zbuffer[overlap, 0] > zbuffer[overlap, 2]).all()
            assert (backface[overlap, 2] > backface[overlap, 0]).all()
            assert "backface_only" in page.inner_text("#render-cap")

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

            refused = page.goto(served + "api/scene-file?scene=scenes/../outside/secret.yaml")
            assert refused.status == 403 and "SECRET" not in page.content()
            assert page.goto(served + "api/scene-file?scene=scenes/overlap.yaml").status == 200
        finally:
            browser.close()
