"""Two renders in one process give independent results: buffers reused across renders (the
scratch pool, the image written over the shading buffer, the depth cue in place) never
reach a returned Result, so a later render leaves an earlier Result's arrays as they were
and the two share no memory."""

import numpy as np
import pytest

import renderlab
from tests.helpers import make_scene

_FIELDS = ("image", "alpha", "depth", "object_id")


def _scene(colour, opacity=1.0, **render):
    return make_scene(
        [{"name": "ball", "shape": {"type": "sphere", "subdivisions": 2}, "material": "a"},
         {"name": "pane", "shape": {"type": "plane", "size": [1.5, 1.5]}, "material": "b",
          "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90},
                        "translate": [0.8, 0, 2]}}],
        {"a": {"kd": colour, "emission": [0.5 * c for c in colour]},
         "b": {"kd": [0.3, 0.6, 0.2], "opacity": opacity}},
        [{"type": "ambient", "intensity": 0.1}, {"type": "point", "position": [2, 3, 5],
                                                  "intensity": 20}],
        {"type": "perspective", "origin": [0, 0, 6], "target": [0, 0, 0]}, 48, 40,
        render=render)


def _arrays(result):
    return [getattr(result, f) for f in _FIELDS] + [
        result.fragments.prim, result.fragments.depth, result.fragments.bary]


@pytest.mark.parametrize("render", [
    {"visibility": "zbuffer"},
    {"visibility": "zbuffer", "samples": 4, "depth_cue": {"near": 4, "far": 8, "min": 0.2,
                                                          "max": 1.0}},
    {"visibility": "abuffer", "samples": 4, "opacity": 0.5}], ids=["zbuffer", "depth cue", "abuffer"])
def test_a_later_render_leaves_an_earlier_result_alone(render):
    render = dict(render)
    opacity = render.pop("opacity", 1.0)
    first = renderlab.render(_scene([0.9, 0.1, 0.1], opacity, **render))
    kept = [a.copy() for a in _arrays(first)]
    second = renderlab.render(_scene([0.1, 0.1, 0.9], opacity, **render))
    for a, k in zip(_arrays(first), kept):
        np.testing.assert_array_equal(a, k)
    for a in _arrays(first):
        assert not any(np.shares_memory(a, b) for b in _arrays(second))
    # the scenes differ in the ball's colour only: the images must differ
    assert not np.array_equal(first.image, second.image)
    if opacity < 1:  # the transparent pane went through the compositing's leased buffers
        assert first.stats["shading"]["composite_layers"] >= 2
