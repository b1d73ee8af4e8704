"""Empty scenes: nothing to draw must give the background, under every method, and never
a crash or a NaN. ``objects: []`` is refused by the loader (a scene needs an object) in
one line; an object behind the camera, one outside the view, one whose faces are all
degenerate (the build drops them) and a Geometry with no faces at all are drawn as
empty images.
"""

from __future__ import annotations

import numpy as np
import pytest

from renderlab.config.loader import scene_from_dict
from renderlab.errors import RenderlabError
from tests.helpers import look_at, mesh
from tests.stress.common import (SHADE, assert_finite, assert_fragments_finite,
                                 polygons, render_every_method, scene, visibility_every_method,
                                 with_render)

BACKGROUND = [0.2, 0.3, 0.4]


def test_no_objects_is_one_line():
    d = {"image": {"width": 8, "height": 8},
         "camera": {"type": "perspective", "origin": [0, 0, 5], "target": [0, 0, 0]},
         "materials": {"m": {}}, "objects": []}
    with pytest.raises(RenderlabError) as info:
        scene_from_dict(d)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and "objects" in msg, msg


CUBE = {"shape": {"type": "cube"}, "material": "m"}
EMPTY_VIEWS = {
    "behind the camera": [dict(CUBE, transform={"translate": [0, 0, 9]})],
    "outside the view": [dict(CUBE, transform={"translate": [40, 0, 0]})],
    "beyond far": [dict(CUBE, transform={"translate": [0, 0, -500]})],
    "all degenerate": [polygons([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])],
}


@pytest.mark.filterwarnings("error::RuntimeWarning")  # culling.py once warned inf - inf
@pytest.mark.parametrize("case", EMPTY_VIEWS)
def test_nothing_visible_is_the_background(case):
    objs = EMPTY_VIEWS[case]
    d = dict(width=12, height=10)
    sc = scene(objs, **d)
    sc = sc.model_copy(update={"image": sc.image.model_copy(update={"background": BACKGROUND})})
    for m, r in render_every_method(sc).items():
        assert_finite(r)
        assert (r.object_id == -1).all(), m
        assert np.allclose(r.image, np.float32(BACKGROUND)), (m, r.image[0, 0])
        assert (r.alpha == 0).all() and np.isinf(r.depth).all(), m
    for shading in SHADE:
        assert_finite(__import__("renderlab").render(with_render(sc, shading=shading)))


def test_geometry_without_faces():
    g = mesh(np.zeros((0, 3)), np.zeros((0, 3), int))
    cam = look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), width=8, height=6)
    for m, fb in visibility_every_method(g, cam).items():
        assert_fragments_finite(fb)
        assert fb.prim.shape == (6, 8, 1) and (fb.prim == -1).all(), m
        assert np.isinf(fb.depth).all(), m
