"""``shadow_map`` against ``ray``: the same lit and shadowed pixels away from the shadow's edge."""

from __future__ import annotations

import numpy as np
import pytest

import renderlab
from tests.helpers import make_scene


def _scene(shadows, light, **render):
    return make_scene(
        [{"name": "floor", "shape": {"type": "plane", "size": [12, 12]}},
         {"name": "ball", "shape": {"type": "sphere", "subdivisions": 4}, "smooth": True,
          "transform": {"scale": 0.8, "translate": [0, 1.2, 0]}},
         {"name": "post", "shape": {"type": "cylinder", "segments": 24},
          "transform": {"scale": [0.2, 1.0, 0.2], "translate": [1.6, 1.0, -0.8]}}],
        {"m": {"ka": [0.2, 0.2, 0.2], "kd": [0.7, 0.7, 0.7]}},
        [{"type": "ambient", "intensity": [1, 1, 1]}, light],
        {"type": "perspective", "origin": [0, 7, 7], "target": [0, 0, 0], "fov": 45},
        96, 72, render={"shadows": shadows, **render})


def _dilate(mask, k):
    out = mask.copy()
    for _ in range(k):
        grown = out.copy()
        for axis in (0, 1):
            for step in (1, -1):
                grown |= np.roll(out, step, axis=axis)
        out = grown
    return out


@pytest.mark.parametrize("light", [
    {"type": "point", "position": [0.7, 5.0, 0.4], "intensity": [9, 9, 9]},
    {"type": "directional", "direction": [-0.4, -1.0, 0.3], "intensity": [1, 1, 1]},
])
def test_shadow_maps_and_rays_agree_away_from_the_edge(light):
    ray = renderlab.render(_scene("ray", light))
    plain = renderlab.render(_scene("none", light))
    smap = renderlab.render(_scene("shadow_map", light, shadow_map={"size": 1024, "pcf": 1}))
    in_ray = (ray.image != plain.image).any(axis=2)
    in_map = (smap.image != plain.image).any(axis=2)
    assert in_ray.sum() > 100                      # there is a shadow to agree about
    edge = _dilate(in_ray, 2) & ~_erode(in_ray, 2)
    # and away from the terminators, where N.L -> 0 and the map's slope-scaled bias is
    # at its cap (the light adds under a tenth of its peak there)
    dark = {**light, "intensity": [0, 0, 0]}
    share = (plain.image - renderlab.render(_scene("none", dark)).image).max(axis=2)
    faint = share < 0.1 * share.max()
    differ = (in_ray != in_map) & ~faint
    assert not (differ & ~edge).any(), np.argwhere(differ & ~edge)[:10]
    assert smap.stats["shadows"]["shadow_maps"]["maps_rendered"] >= 1


def _erode(mask, k):
    return ~_dilate(~mask, k)


def test_shadow_maps_that_would_not_fit_are_refused_before_any_is_drawn():
    from renderlab.errors import RenderlabError

    light = {"type": "area", "center": [0, 4, 0], "u": [1, 0, 0], "v": [0, 0, 1],
             "radiance": [1, 1, 1], "samples": 4096}
    with pytest.raises(RenderlabError) as err:
        renderlab.render(_scene("shadow_map", light, shadow_map={"size": 8192}))
    text = str(err.value)
    assert "render.shadow_map.size" in text and "lights[1] (area, 4096 source(s))" in text
    assert "shadows: ray" in text and len(text.splitlines()) == 1
