"""The llvmpipe anchor at its best: the shader made for the scene draws renderlab's image.

The bench compares renderlab with Mesa's llvmpipe running the fragment shader a GL
programmer writes for the scene (``benchmarks/llvmpipe.py``: lights, material and eye as
constants). It is only a fair anchor if it computes the same thing: drawn into RGBA32F it
must give renderlab's depth buffer + Phong image (RMSE below 1e-3) on the same pixels, and
into RGBA8 the same image rounded to 8 bits. Skipped where llvmpipe cannot be opened (no
moderngl or no Mesa EGL), except under CI (``RENDERLAB_REQUIRE_LLVMPIPE=1``).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import renderlab
from benchmarks.bench_scenes import build
from benchmarks.physical_limit import FLOPS_PER_LIGHT, FLOPS_PER_SAMPLE, limit_ms
from renderlab.scene.lights import light_table, material_table
from tests.helpers import make_scene

llvmpipe = pytest.importorskip("benchmarks.llvmpipe")

LIGHTS = [{"type": "ambient", "intensity": 0.2},
          {"type": "point", "position": [2, 3, 4], "intensity": 30,
           "attenuation": [1, 0.2, 0.5]},
          {"type": "point", "position": [-3, 1, 3], "intensity": [6, 3, 2]},
          {"type": "directional", "direction": [1, -1, -1], "intensity": [0.2, 0.3, 0.4]}]


def _open(scene):
    result = renderlab.render(scene)
    geo = result.geometry
    try:
        gl = llvmpipe.open_llvmpipe(geo, result.camera,
                                    material_table(scene.materials, geo.material_names),
                                    light_table(scene.lights))
    except llvmpipe.LlvmpipeUnavailable as e:
        if os.environ.get("RENDERLAB_REQUIRE_LLVMPIPE"):
            raise
        pytest.skip(f"llvmpipe not available: {e}")
    return result, gl


SCENES = {
    "bench sphere-20k": lambda: build("sphere-20k", width=256, height=256),
    "three lights, attenuated": lambda: make_scene(
        {"shape": {"type": "uv_sphere", "stacks": 24, "slices": 48}, "smooth": True},
        {"m": {"ka": [0.2, 0.1, 0.1], "kd": [0.6, 0.5, 0.3], "ks": 0.4, "shininess": 12}},
        LIGHTS, {"type": "perspective", "origin": [0, 0.5, 4], "target": [0, 0, 0]},
        160, 120),
    "no specular, orthographic": lambda: make_scene(
        {"shape": {"type": "torus"}, "smooth": True},
        {"m": {"kd": [0.5, 0.6, 0.7], "ks": 0.0}}, LIGHTS,
        {"type": "orthographic", "origin": [0, 3, 3], "target": [0, 0, 0], "height": 4.5},
        160, 120),
}


@pytest.mark.parametrize("name", SCENES)
def test_generated_shader_draws_renderlabs_image(name):
    result, gl = _open(SCENES[name]())
    try:
        mine = result.object_id >= 0
        for target in ("rgba32f", "rgba8"):
            gl[target].time_frame()
            cover = gl[target].coverage()
            # the same pixels: llvmpipe's rasterizer and the depth buffer sample pixel centres
            assert np.count_nonzero(cover ^ mine) <= 0.001 * mine.sum(), target
            both = cover & mine
            want = result.image[both]
            if target == "rgba8":
                want = np.round(np.clip(want, 0.0, 1.0) * 255.0) / 255.0
            rmse = float(np.sqrt(np.mean((gl[target].image()[both] - want) ** 2)))
            assert rmse < 1e-3, (target, rmse)
    finally:
        llvmpipe.release_all(gl)


def test_shader_is_made_for_the_scene():
    scene = SCENES["three lights, attenuated"]()
    result = renderlab.render(scene)
    geo = result.geometry
    src = llvmpipe.fragment_shader(result.camera, material_table(scene.materials,
                                                                 geo.material_names),
                                   0, light_table(scene.lights))
    # constants, not uniform arrays and loops: one block per light
    assert "uniform" not in src and "for (" not in src
    assert src.count("if (nl > 0.0)") == 3
    assert "vec3(2.0, 3.0, 4.0)" in src and "(1.0 / (1.0 + 0.2 * d + 0.5 * d * d))" in src
    # coefficients written whole (11 stays 11), unit ones and zero terms left out
    assert llvmpipe._attenuation(1.0, 11.0, 1.0) == "(1.0 / (1.0 + 11.0 * d + d * d))"
    assert llvmpipe._attenuation(0.0, 0.0, 1.0) == "(1.0 / (d * d))"
    assert llvmpipe._attenuation(1.0, 0.0, 0.0) == ""
    # the default inverse-square falloff with its zero terms left out
    assert "(1.0 / (d * d))" in src.split("vec3(-3.0, 1.0, 3.0)")[1].split("} }")[0]


def test_physical_limit_is_the_slower_of_memory_and_arithmetic():
    mach = {"bandwidth_gbs": 10.0, "gflops": 100.0}
    lim = limit_ms(10 ** 8, 10 ** 6, 2, mach)
    assert lim["memory_ms"] == pytest.approx(10.0)
    assert lim["compute_ms"] == pytest.approx(1e6 * (FLOPS_PER_SAMPLE + 2 * FLOPS_PER_LIGHT)
                                              / 1e11 * 1e3)
    assert lim["limit_ms"] == max(lim["memory_ms"], lim["compute_ms"])
