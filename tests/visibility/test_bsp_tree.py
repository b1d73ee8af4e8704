"""The BSP tree (``render.visibility: bsp_tree``): the tree is built once per geometry, holds
every face, splits what a cyclic overlap needs split, its pieces tile their faces, its walk
paints back to front from either side, the readable reference builds and paints exactly
what the compiled version does, and ``renderlab explain`` draws its partition.

That its visible surface is the depth buffer's at every sample is checked, with every other
method's, by ``test_every_method.py``.
"""

import numpy as np
import pytest

import renderlab
from renderlab.registry import VISIBILITY
from renderlab.visibility.backface import front_facing
from renderlab.visibility.bsp_tree import kernel, reference, tree
from tests.helpers import (ROOT, cube, cyclic_bars, look_at, mesh, pixel_ortho,
                           random_triangles, raster_square, stack, tol)

W, H = 24, 18


def _run(g, cam, mask=None, samples=1, **kw):
    return VISIBILITY["bsp_tree"](g, cam, mask, samples, **kw)


def _parallel_quads():
    """Two parallel squares facing +z, at z = 0 (faces 0, 1) and z = -1 (faces 2, 3), the
    far one larger so that it shows around the near one from +z."""
    near = (np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float),
            np.array([[0, 1, 2], [0, 2, 3]]))
    far = (np.array([[-2, -2, -1], [2, -2, -1], [2, 2, -1], [-2, 2, -1]], float),
           np.array([[0, 1, 2], [0, 2, 3]]))
    return mesh(*stack(near, far))


def _polygon_area(p):
    p = np.asarray(p, np.float64)
    return 0.5 * np.linalg.norm(np.cross(p[1:-1] - p[0], p[2:] - p[0]).sum(axis=0))


# --------------------------------------------------------------------------- the build
def test_the_tree_is_built_once_per_scene(monkeypatch):
    """Built once for a scene's triangles: a second render (another camera, another
    Geometry object holding the same triangles) finds it; other triangles get their own."""
    from collections import OrderedDict

    import renderlab.scene.derived as derived

    monkeypatch.setattr(derived, "_KEPT", OrderedDict())
    built = []
    real = tree.build_tree

    def counting(vertices, faces):
        built.append(len(faces))
        return real(vertices, faces)

    monkeypatch.setattr(tree, "build_tree", counting)
    g = cyclic_bars()
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    _run(g, cam)
    first = tree.scene_tree(g)
    _run(g, look_at((1.0, 2.0, -5.0), (0, 0, 0), fov=45, width=W, height=H), samples=4)
    assert tree.scene_tree(g) is first and built == [6]
    same = cyclic_bars()                                    # the same triangles, another Geometry
    _run(same, cam)
    assert same is not g and tree.scene_tree(same) is first and built == [6]
    moved = mesh(g.vertices + 1.0, g.faces)           # other triangles
    _run(moved, cam)
    assert tree.scene_tree(moved) is not first and built == [6, 6]


def test_every_face_is_in_the_tree_and_its_pieces_tile_it():
    g = random_triangles(7, 30)
    t = tree.build_tree(g.vertices, g.faces)
    pieces = t.pieces()
    faces = np.array([f for f, _, _ in pieces])
    assert set(faces.tolist()) == set(range(g.n_faces))
    assert t.n_pieces == g.n_faces + t.splits and t.splits > 0
    # a split replaces one polygon by two: the pieces of a face cover exactly its area
    area = np.zeros(g.n_faces)
    for f, _, corners in pieces:
        area[f] += _polygon_area(corners)
    whole = np.array([_polygon_area(g.vertices[face]) for face in g.faces])
    np.testing.assert_allclose(area, whole, rtol=tol.f64_loose)
    # each node lists its splitter, and the depths are those of a binary tree
    assert (t.node_face >= 0).all()
    for node in range(t.n_nodes):
        own = t.piece_face[t.node_pieces[t.node_first[node]:][:t.node_count[node]]]
        assert t.node_face[node] in own
        for child in (t.node_front[node], t.node_back[node]):
            if child >= 0:
                assert t.node_depth[child] == t.node_depth[node] + 1
    assert t.depth == t.node_depth.max()


def test_a_cyclic_overlap_is_split():
    g = cyclic_bars()
    t = tree.build_tree(g.vertices, g.faces)
    assert t.splits > 0 and t.n_pieces > g.n_faces
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    fb = _run(g, cam)
    assert fb.stats["bsp_splits"] == t.splits and fb.stats["bsp_pieces"] == t.n_pieces
    np.testing.assert_array_equal(fb.prim, VISIBILITY["zbuffer"](g, cam, None, 1).prim)


def test_a_convex_object_needs_no_split():
    """Every face of a convex object has the others behind its plane (or on it: faces
    sharing an edge with it), so nothing is split, and the tolerance keeps the faces that
    only touch a plane whole."""
    g = mesh(*stack(cube((0.0, 0.0, 0.0), (1.0, 0.7, 0.4), np.eye(3))))
    t = tree.build_tree(g.vertices, g.faces)
    assert t.splits == 0 and t.n_pieces == g.n_faces


# --------------------------------------------------------------------------- the walk
@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_back_to_front_from_either_side(kind):
    """Seen from +z the square at z = -1 is painted first, from -z the one at z = 0: the
    walk's order flips with the eye's side of each plane, in both implementations."""
    g = _parallel_quads()
    t = tree.scene_tree(g)
    normals, origins, _ = tree.face_planes(g.vertices, g.faces)
    root, _ = reference.build_tree(g.vertices, g.faces)
    for z_eye, far_faces in ((6.0, {2, 3}), (-6.0, {0, 1})):
        cam = look_at((0.3, 0.2, z_eye), (0, 0, -0.5), fov=50, width=W, height=H,
                      kind=kind, ortho_height=6.0)
        order = np.empty(t.n_nodes, np.int32)
        assert kernel.back_to_front(t.node_face, t.node_front, t.node_back, t.normals,
                                    t.origins, cam.eye, cam.forward, cam.perspective,
                                    order) == t.n_nodes
        painted = [set(t.piece_face[t.node_pieces[t.node_first[n]:][:t.node_count[n]]])
                   for n in order]
        assert painted[0] == far_faces and len(painted) == 2
        walked = reference.back_to_front(root, normals, origins, cam)
        assert [{p.face for p in n.pieces} for n in walked] == painted
        # the near square shows where it covers the far one, painted later
        rec = {}
        fb = _run(g, cam, record=rec)
        step = rec["paint_step"]
        near_px = np.isin(fb.prim[..., 0], sorted({0, 1, 2, 3} - far_faces))
        far_px = np.isin(fb.prim[..., 0], sorted(far_faces))
        assert near_px.any() and (step[near_px] == 1).all()
        assert (step[far_px] == 0).all() and (step[fb.prim[..., 0] < 0] == -1).all()


def test_coplanar_polygons_meet_as_in_the_depth_buffer():
    """Two coplanar overlapping squares share one node; where they overlap the raster
    core's depth settles them (first listed on equal depth), as the depth buffer does."""
    w = h = 16
    g = mesh(*stack(raster_square(1.0, 1.0, 11.0, 11.0, -1.0, w, h),
                    raster_square(5.0, 5.0, 15.0, 15.0, -1.0, w, h)))
    t = tree.build_tree(g.vertices, g.faces)
    assert t.n_nodes == 1 and t.n_pieces == 4
    for samples in (1, 4):
        fb = _run(g, pixel_ortho(w, h), samples=samples)
        assert fb.stats["coplanar_ties"] > 0
        np.testing.assert_array_equal(
            fb.prim, VISIBILITY["zbuffer"](g, pixel_ortho(w, h), None, samples).prim)


# --------------------------------------------------------------------------- reference
@pytest.mark.parametrize("case", ["bars", "triangles", "triangles-ortho", "cubes-culled"])
def test_reference_builds_and_paints_what_the_kernel_does(case):
    if case == "bars":
        g, cam, mask = cyclic_bars(), look_at((0.5, -0.4, 6.0), (0, 0, 0), fov=45, width=W,
                                        height=H), None
    elif case.startswith("triangles"):
        g = random_triangles(11, 24)
        cam = look_at((0.2, 0.1, 4.0), (0, 0, -1), fov=60, width=W, height=H, near=0.5,
                      kind="orthographic" if case.endswith("ortho") else "perspective",
                      ortho_height=6.0)
        mask = None
    else:
        rng = np.random.default_rng(3)
        parts = []
        for _ in range(4):
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            parts.append(cube(rng.uniform([-2, -2, -5], [2, 2, 0]),
                              rng.uniform(0.3, 1.2, 3), q, interleaved=False))
        g = mesh(*stack(*parts))
        cam = look_at((0.0, 0.5, 5.0), (0, 0, -2), fov=55, width=W, height=H, near=0.5)
        mask = front_facing(g, cam)
    _, size = reference.build_tree(g.vertices, g.faces)
    t = tree.build_tree(g.vertices, g.faces)
    assert size == {"nodes": t.n_nodes, "depth": t.depth, "pieces": t.n_pieces,
                    "splits": t.splits}
    for samples in (1, 4):
        k = _run(g, cam, mask, samples)
        r = _run(g, cam, mask, samples, implementation="reference")
        np.testing.assert_array_equal(r.prim, k.prim)
        np.testing.assert_array_equal(r.depth, k.depth)
        assert r.stats == {**k.stats, "implementation": "reference"}


# --------------------------------------------------------------------------- explain
def test_explain_draws_the_partition(tmp_path):
    from PIL import Image

    from renderlab.explain import explain

    scene = renderlab.load_scene(ROOT / "configs/spheres-shading.yaml",
                                 ["image.width=64", "image.height=36",
                                  "render.visibility=bsp_tree"])
    doc = explain(scene, tmp_path, reference=False)
    assert doc["figures"]["bsp_partition"] == "bsp_partition.png"
    with Image.open(tmp_path / "bsp_partition.png") as im:
        assert im.format == "PNG" and im.size[0] > 400
    numbers = doc["bsp_tree"]
    plain = renderlab.render(scene)
    st = plain.stats["visibility"]
    assert (numbers["nodes"], numbers["depth"], numbers["pieces"], numbers["splits"]) == \
        (st["bsp_nodes"], st["bsp_depth"], st["bsp_pieces"], st["bsp_splits"])
    assert numbers["pieces"] == numbers["faces"] + numbers["splits"]
    assert numbers["steps"] == numbers["nodes"]
    assert numbers["visible_samples"] == int((plain.fragments.prim >= 0).sum())
    # overdraw: every visible sample was painted at least once
    assert numbers["samples_painted"] >= numbers["visible_samples"] > 0
