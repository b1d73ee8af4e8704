"""Ray casting: its BVH (every face in exactly one leaf, boxes that hold their triangles),
built once per scene across renders, and the traversal cost it records."""

from collections import OrderedDict

import numpy as np

import renderlab
from renderlab.visibility.ray_casting import bvh as bvh_module
from tests.helpers import ROOT, mesh, pixel_ortho, raster_square, stack

SCENE = ROOT / "configs/concave-torus.yaml"
SMALL = ["image.width=48", "image.height=36", "render.visibility=ray_casting"]


def test_every_face_is_in_one_leaf_whose_box_holds_it():
    scene = renderlab.load_scene(SCENE, SMALL)
    g = renderlab.render(scene).geometry
    b = bvh_module.build_bvh(g.vertices, g.faces)
    leaves = np.flatnonzero(b.left < 0)
    seen = np.concatenate([b.order[b.start[n]:b.start[n] + b.count[n]] for n in leaves])
    assert sorted(seen.tolist()) == list(range(g.n_faces))
    assert b.count[leaves].max() <= bvh_module.LEAF_SIZE
    corners = g.vertices[g.faces]
    for n in leaves:
        tri = corners[b.order[b.start[n]:b.start[n] + b.count[n]]]
        assert (tri >= b.lo[n]).all() and (tri <= b.hi[n]).all()
    inner = np.flatnonzero(b.left >= 0)
    for n in inner:                      # a parent's box holds its children's
        for c in (b.left[n], b.right[n]):
            assert (b.lo[c] >= b.lo[n]).all() and (b.hi[c] <= b.hi[n]).all()
    assert b.depth <= int(np.ceil(np.log2(g.n_faces))) + 2     # median split: balanced


def test_the_bvh_is_built_once_per_scene_across_renders(monkeypatch):
    import renderlab.scene.derived as derived

    monkeypatch.setattr(derived, "_KEPT", OrderedDict())
    built = []
    real = bvh_module.build_bvh

    def counting(vertices, faces, *a, **k):
        built.append(len(faces))
        return real(vertices, faces, *a, **k)

    monkeypatch.setattr(bvh_module, "build_bvh", counting)
    scene = renderlab.load_scene(SCENE, SMALL)
    first = renderlab.render(scene)
    second = renderlab.render(renderlab.load_scene(SCENE, SMALL + ["render.samples=4"]))
    assert first.geometry is not second.geometry          # each render its own Geometry
    assert len(built) == 1
    renderlab.render(renderlab.load_scene(SCENE, SMALL + ["objects[0].transform.scale=0.5"]))
    assert len(built) == 2                                 # other triangles: another tree


def test_the_recorded_cost_matches_the_counters():
    w = h = 16
    g = mesh(*stack(raster_square(2.0, 2.0, 10.0, 10.0, -1.0, w, h),
                    raster_square(6.0, 6.0, 14.0, 14.0, -2.0, w, h)))
    from renderlab.visibility.ray_casting import ray_casting

    record = {}
    fb = ray_casting(g, pixel_ortho(w, h), None, 1, record=record)
    assert record["ray_tests"].sum() == fb.stats["triangles_tested"]
    assert record["ray_visits"].sum() == fb.stats["boxes_entered"]
    # a ray that misses every box tests nothing
    assert record["ray_tests"][0, 0] == 0 and record["ray_visits"][0, 0] <= 1
    # a ray through the nearer square stops before the farther one's leaves can add much
    assert record["ray_tests"][4, 4] >= 1
