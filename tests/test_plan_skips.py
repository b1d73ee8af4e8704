"""The plan skips what a scene does not need, says so, and the image does not change.

For every rule: the skip is recorded (plan step, stats) and the image is compared with the
path that does not skip (the rule switched off, or the scene changed so it no longer
applies), bit for bit. Every rule here is exact (no float tolerance is needed): a skipped
term, light or object contributes exactly +0.0 or nothing at all.
"""

import numpy as np
import pytest

import renderlab
import renderlab.plan as plan_mod
from renderlab import culling
from renderlab.config.loader import scene_from_dict

SHADINGS = ("phong", "gouraud", "flat", "fast_phong")


def _scene(objects=None, lights=None, materials=None, camera=None, **extra):
    data = {
        "image": {"width": 40, "height": 32, "background": [0.05, 0.05, 0.1]},
        "camera": camera or {"origin": [0.5, 1.5, 5], "target": [0, 0, 0], "fov": 45},
        "materials": materials or {
            "shiny": {"kd": [0.6, 0.3, 0.2], "ks": 0.5, "shininess": 20},
            "matte": {"kd": [0.2, 0.5, 0.3]}, "floor": {"kd": 0.5}},
        "objects": objects or [
            {"name": "ball", "shape": {"type": "sphere", "subdivisions": 2},
             "material": "shiny", "smooth": True, "transform": {"translate": [-0.7, 0, 0]}},
            {"name": "pot", "shape": {"type": "sphere", "subdivisions": 2},
             "material": "matte", "smooth": True, "transform": {"translate": [0.8, 0, -0.3],
                                                                "scale": 0.7}},
            {"name": "floor", "shape": {"type": "plane", "size": [6, 6]}, "material": "floor",
             "transform": {"translate": [0, -1, 0]}}],
        "lights": lights or [{"type": "ambient", "intensity": 0.1},
                             {"type": "point", "position": [2, 3, 3], "intensity": 9},
                             {"type": "directional", "direction": [0.3, -1, -0.4],
                              "intensity": 0.6}],
    }
    data.update(extra)
    return scene_from_dict(data)


def _steps(result):
    return {s.stage: s for s in result.plan.steps}


def _same(a, b):
    for name in ("image", "alpha", "depth", "object_id"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# --------------------------------------------------------------------------- specular
@pytest.mark.parametrize("shading", SHADINGS)
def test_no_specular_term_for_ks_zero(shading, monkeypatch):
    """Materials with ks = 0 are listed; their faces are lit without the specular term
    (the kernels get SPECULAR_NONE for blocks of them); switching the rule off gives the
    same bits."""
    import renderlab.shading.illumination as illum

    scene = _scene(render={"shading": shading, "samples": 4})
    skipped = renderlab.render(scene)
    assert skipped.plan.diffuse_only == ("floor", "matte")
    assert "except materials floor, matte (ks = 0)" in _steps(skipped)["specular"].why
    monkeypatch.setattr(illum, "SKIP_ZERO_SPECULAR", False)
    _same(skipped, renderlab.render(scene))


def test_the_kernels_really_skip_the_specular_term(monkeypatch):
    """The flag decides what the kernels evaluate: a *shiny* material marked as not
    needing the specular term loses its highlight (so the skip is not a no-op), and
    light_block's SPECULAR_NONE leaves the diffuse sums and zeroes the specular ones."""
    import renderlab.shading.illumination as illum
    import renderlab.shading.phong as phong_mod

    scene = _scene(render={"shading": "phong"})
    full = renderlab.render(scene)
    monkeypatch.setattr(phong_mod, "specular_materials",
                        lambda mats: np.zeros(len(mats), np.bool_))
    dull = renderlab.render(scene)
    ball = full.object_id == 0
    assert (full.image[ball] > dull.image[ball] + 1e-3).any()      # the highlight is gone
    np.testing.assert_array_equal(full.image[~ball], dull.image[~ball])

    cols = [np.array([x]) for x in (0, 0, 0, 0, 0, 1.0, 0, 0, 1.0)]       # P, N, V
    points = np.array([[0, 0, 2.0, 1, 1, 1, 1, 0, 0, 0, 0, 0, 1]])
    out = {}
    for model in (0, illum.SPECULAR_NONE):
        acc = [np.zeros(1) for _ in range(6)]
        illum.light_block(1, *cols, np.array([10.0]), points, np.zeros((0, 6)),
                          np.zeros((0, 18)), model, True, *acc, True)
        out[model] = [a[0] for a in acc]
    assert out[0][3] == pytest.approx(1.0) and out[illum.SPECULAR_NONE][3:] == [0, 0, 0]
    assert out[0][:3] == out[illum.SPECULAR_NONE][:3]


# --------------------------------------------------------------------------- lights
def _light_scene(lights, shading="phong", objects=None, **extra):
    return _scene(lights=[{"type": "ambient", "intensity": 0.1}] + lights,
                  objects=objects, render={"shading": shading}, **extra)


BALL_ONLY = [{"name": "ball", "shape": {"type": "sphere", "subdivisions": 3},
              "material": "shiny", "smooth": True}]
FRONT = {"type": "point", "position": [1, 2, 4], "intensity": 6}
BEHIND = [{"type": "point", "position": [-0.5, -1.5, -5], "intensity": 20},
          {"type": "directional", "direction": [0.1, 0.3, 1], "intensity": 2},
          {"type": "area", "center": [-0.5, -1.5, -5], "u": [0.5, 0, 0], "v": [0, 0.5, 0],
           "radiance": 5, "samples": 4}]
ZERO = {"type": "point", "position": [1, 1, 3], "intensity": 0}


@pytest.mark.parametrize("shading", SHADINGS)
def test_lights_that_reach_no_visible_surface_are_dropped(shading):
    """Behind the ball seen from the eye (every visible face turned away from them) and the
    zero-intensity light are dropped and named; the image is that of the scene written
    without them."""
    scene = _light_scene([FRONT, *BEHIND, ZERO], shading, BALL_ONLY)
    res = renderlab.render(scene)
    dropped = {d["light"]: d["why"] for d in res.stats["lights_dropped"]}
    assert dropped == {"lights[2]": "behind every visible face",
                       "lights[3]": "behind every visible face",
                       "lights[4]": "behind every visible face", "lights[5]": "zero intensity"}
    why = _steps(res)["lights"].why
    assert why.startswith("dropped 4 of 5 direct light(s)") and "lights[3] (directional)" in why
    _same(res, renderlab.render(_light_scene([FRONT], shading, BALL_ONLY)))


def test_a_light_is_kept_where_smooth_normals_or_open_surfaces_let_it_in():
    """Conservative, not blind: a light under the open floor is behind the side the eye
    sees and is dropped; a light behind the ball's centre but beside it reaches the faces
    at its silhouette, is kept, and does light the image (removing it changes pixels)."""
    floor = [{"name": "floor", "shape": {"type": "plane", "size": [4, 4]}, "material": "floor",
              "transform": {"translate": [0, -1, 0]}}]
    below = {"type": "point", "position": [0, -3, 0], "intensity": 5}
    res = renderlab.render(_light_scene([FRONT, below], "phong", floor))
    assert [d["light"] for d in res.stats["lights_dropped"]] == ["lights[2]"]
    _same(res, renderlab.render(_light_scene([FRONT], "phong", floor)))

    # behind the ball's centre plane but beside it: the silhouette's faces face it
    graze = {"type": "point", "position": [3.0, 0.2, -0.4], "intensity": 6}
    res = renderlab.render(_light_scene([FRONT, graze], "phong", BALL_ONLY))
    assert res.stats["lights_dropped"] == []
    without = renderlab.render(_light_scene([FRONT], "phong", BALL_ONLY))
    assert (res.image != without.image).any()


def test_smooth_normals_keep_a_light_the_face_planes_would_drop():
    """A coarse smooth ball and a light behind the plane of every visible face: the face
    normals alone would drop it, but the interpolated vertex normals near the silhouette
    turn towards it and Phong lights pixels with it, so the test keeps it."""
    ball = [{"name": "ball", "shape": {"type": "sphere", "subdivisions": 1},
             "material": "shiny", "smooth": True}]
    light = {"type": "point", "position": [2.32, -0.7, -5.38], "intensity": 20}
    cam = {"origin": [0, 0, 5], "target": [0, 0, 0], "fov": 40}
    res = renderlab.render(_light_scene([light], "phong", ball, camera=cam,
                                        image={"width": 160, "height": 128}))
    g = res.geometry
    front = g.faces[culling_front(res)]
    fn = np.cross(g.vertices[front[:, 1]] - g.vertices[front[:, 0]],
                  g.vertices[front[:, 2]] - g.vertices[front[:, 0]])
    towards = (fn[:, None, :] * (np.array(light["position"]) - g.vertices[front])).sum(-1)
    assert (towards < 0).all()                       # behind every visible face's plane
    assert res.stats["lights_dropped"] == []
    without = renderlab.render(_light_scene([], "phong", ball, camera=cam,
                                            image={"width": 160, "height": 128}))
    assert (res.image != without.image).any()        # and it does light some pixels


def culling_front(res):
    from renderlab.visibility.backface import front_facing

    return front_facing(res.geometry, res.camera)


def test_a_light_that_only_reaches_hidden_surfaces_is_dropped():
    """A light between a wall and the ball the wall hides lights the ball's front and the
    wall's back, neither of which any pixel sees: dropped, same image as without it."""
    objects = [
        {"name": "ball", "shape": {"type": "sphere", "subdivisions": 2}, "material": "shiny",
         "smooth": True, "transform": {"translate": [0, 0, -3]}},
        {"name": "wall", "shape": {"type": "plane", "size": [8, 8]}, "material": "matte",
         "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90}, "translate": [0, 0, 0]}}]
    hidden = {"type": "point", "position": [0, 0, -1.2], "intensity": 5}
    cam = {"origin": [0, 0, 4], "target": [0, 0, 0], "fov": 45}
    res = renderlab.render(_light_scene([FRONT, hidden], "gouraud", objects, camera=cam))
    assert set(np.unique(res.object_id)) == {1}                 # only the wall is seen
    assert [d["light"] for d in res.stats["lights_dropped"]] == ["lights[2]"]
    _same(res, renderlab.render(_light_scene([FRONT], "gouraud", objects, camera=cam)))


def test_no_lights_step_without_direct_lights():
    res = renderlab.render(_scene(lights=[{"type": "ambient", "intensity": 0.3}]))
    assert "lights" not in _steps(res) and res.stats["lights_dropped"] == []


# --------------------------------------------------------------------------- vertex normals
def test_no_vertex_normals_for_flat_shading():
    """Every object flat-shaded: smooth objects' vertex normals are not computed (zeros,
    Geometry.vertex_normals False), the plan says so, and the image equals the one built
    with them; a Phong render handed that geometry rebuilds it with normals."""
    scene = _scene(render={"shading": "flat", "samples": 4})
    res = renderlab.render(scene)
    step = _steps(res)["vertex_normals"]
    assert not step.ran and "not computed for the smooth object(s) ball, pot" in step.why
    g = res.geometry
    assert g.vertex_normals is False
    assert not g.normals[np.unique(g.faces[g.object_smooth[g.face_object]])].any()
    full = renderlab.render(scene, vertex_normals=True)
    assert full.geometry.vertex_normals and np.abs(full.geometry.normals).sum() > 0
    _same(res, full)

    phong = renderlab.render(_scene(render={"shading": "phong"}), geometry=res.geometry)
    assert phong.geometry.vertex_normals
    _same(phong, renderlab.render(_scene(render={"shading": "phong"})))
    assert _steps(phong)["vertex_normals"].ran


def test_reference_hash_is_of_the_full_geometry():
    """A reference made from a flat render's geometry is that of the full build."""
    from renderlab.reference import reference_hash
    from renderlab.scene.build import build_geometry

    scene = _scene(render={"shading": "flat"})
    res = renderlab.render(scene)
    assert not res.geometry.vertex_normals
    assert reference_hash(scene, res.geometry) == reference_hash(
        scene, build_geometry(scene, scene.base_dir))


# --------------------------------------------------------------------------- frustum
def _ball(name, at, scale=0.5):
    return {"name": name, "shape": {"type": "sphere", "subdivisions": 1}, "material": "shiny",
            "smooth": True, "transform": {"translate": at, "scale": scale}}


@pytest.mark.parametrize("camera", [
    {"type": "perspective", "origin": [0, 0, 10], "target": [0, 0, 0], "fov": 40,
     "near": 2, "far": 30},
    {"type": "orthographic", "origin": [0, 0, 10], "target": [0, 0, 0], "height": 8,
     "near": 2, "far": 30}], ids=["perspective", "orthographic"])
@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "depth_sort"])
def test_objects_outside_the_frustum_are_dropped(camera, visibility, monkeypatch):
    """One ball beyond each frustum plane, one straddling the right plane, one inside:
    the six outside are dropped (the stats and the plan name them and the plane), the
    straddling one is kept, and the image equals the render that tests no object."""
    from renderlab.scene.camera import camera_from_config

    w, h = 40, 30
    cam = camera_from_config(scene_from_dict({
        "image": {"width": w, "height": h}, "camera": camera, "materials": {"m": {}},
        "objects": [{"shape": {"type": "cube"}, "material": "m"}]}).camera, w, h)
    edge = cam.half_width * (10.0 if cam.perspective else 1.0)   # the right plane at z = 0
    # "straddle": its centre is 0.6 beyond the right plane, its radius 1 reaches back in
    objects = [_ball("inside", [0, 0, 0]), _ball("straddle", [edge + 0.6, 0, 0], 1.0),
               _ball("near", [0, 0, 9]), _ball("far", [0, 0, -25]),
               _ball("left", [-12, 0, 0]), _ball("right", [12, 0, 0]),
               _ball("bottom", [0, -9, 0]), _ball("top", [0, 9, 0])]
    scene = scene_from_dict({
        "image": {"width": w, "height": h}, "camera": camera,
        "materials": {"shiny": {"kd": 0.6, "ks": 0.3, "shininess": 10}},
        "objects": objects, "render": {"visibility": visibility},
        "lights": [{"type": "ambient", "intensity": 0.2},
                   {"type": "point", "position": [3, 4, 8], "intensity": 40}]})
    res = renderlab.render(scene)
    names = ["near", "far", "left", "right", "bottom", "top"]
    assert sorted(res.stats["objects_outside_frustum"]) == sorted(names)
    why = _steps(res)["frustum"].why
    for name in names:
        assert f"{name} (beyond the {name} plane)" in why
    assert {0, 1} <= set(np.unique(res.object_id))          # inside and straddle are drawn

    # independent check: every vertex of a dropped ball is outside the frustum
    cam = res.camera
    for i, name in enumerate(res.geometry.object_names):
        v = res.geometry.vertices[np.unique(res.geometry.faces[res.geometry.face_object == i])]
        rel = v - cam.eye
        d, x, y = rel @ cam.forward, rel @ cam.right, rel @ cam.up
        sx, sy = (cam.half_width * d, cam.half_height * d) if cam.perspective else (
            cam.half_width, cam.half_height)
        out = {"near": d < cam.near, "far": d > cam.far, "left": x < -sx, "right": x > sx,
               "bottom": y < -sy, "top": y > sy}
        if name in names:
            assert out[name].all(), name
        else:
            assert not any(o.all() for o in out.values()), name

    monkeypatch.setattr(culling, "outside_frustum",
                        lambda geometry, camera, reasons=None: np.zeros(
                            len(geometry.object_names), bool))
    kept = renderlab.render(scene)
    assert kept.stats["objects_outside_frustum"] == []
    _same(res, kept)


# --------------------------------------------------------------------------- back faces
@pytest.mark.parametrize("shading", SHADINGS)
def test_backface_culling_auto_is_recorded_and_changes_nothing(shading):
    """auto culls the closed balls (eye outside), keeps the open floor, says which and
    why; the image equals backface_culling: off."""
    res = renderlab.render(_scene(render={"shading": shading}))
    why = _steps(res)["backface"].why
    assert "culled ball, pot (closed, eye outside its bounding box)" in why
    assert "kept floor (open mesh)" in why and res.stats["faces_culled"] > 0
    off = renderlab.render(_scene(render={"shading": shading, "backface_culling": "off"}))
    assert off.stats["faces_culled"] == 0 and not _steps(off)["backface"].ran
    _same(res, off)


# --------------------------------------------------------------------------- fragment lists
def test_no_fragment_lists_without_transparency_or_samples(monkeypatch):
    """The A-buffer with one sample and nothing transparent runs the depth buffer (no
    lists) and says so; forcing the A-buffer's lists gives the same bits. With samples
    or transparency it keeps its lists."""
    scene = _scene(render={"visibility": "abuffer"})
    res = renderlab.render(scene)
    assert res.plan.visibility_run == "zbuffer" and res.fragments.lists is None
    assert "reduces to the depth buffer" in _steps(res)["visibility"].why
    monkeypatch.setattr(plan_mod, "_visibility_run", lambda s: ("abuffer", "forced"))
    forced = renderlab.render(scene)
    assert forced.fragments.lists is not None
    _same(res, forced)
    monkeypatch.undo()
    with_samples = renderlab.render(_scene(render={"visibility": "abuffer", "samples": 4}))
    assert with_samples.plan.visibility_run == "abuffer"


# --------------------------------------------------------------------------- depth cue
def test_no_depth_cue_stage_when_unset():
    """Unset: the step says so and the stage does not run; the image equals a depth cue
    whose factor is 1 everywhere (the stage running and changing nothing)."""
    res = renderlab.render(_scene())
    assert _steps(res)["depth_cue"].why == "render.depth_cue not set"
    assert not _steps(res)["depth_cue"].ran and "depth_cue" not in res.timings
    cued = renderlab.render(_scene(render={"depth_cue": {"near": 1, "far": 9, "min": 1.0,
                                                         "max": 1.0}}))
    assert _steps(cued)["depth_cue"].ran and "depth_cue" in cued.timings
    _same(res, cued)


# --------------------------------------------------------------------------- reference
def test_no_reference_render_when_the_cache_is_current(tmp_path, monkeypatch, capsys):
    """`renderlab reference` twice: the second finds the hash current, says "up to date"
    and renders nothing (the renderer is replaced by one that fails); the files stay."""
    import renderlab.reference.render as render_mod
    from renderlab.commands import reference_command

    path = tmp_path / "tiny.yaml"
    path.write_text(
        "name: tiny\nimage: {width: 12, height: 10}\n"
        "camera: {origin: [0, 2, 4], target: [0, 0, 0], fov: 50}\n"
        "materials: {m: {kd: 0.5}}\n"
        "objects: [{shape: {type: plane, size: [3, 3]}, material: m}]\n"
        "lights: [{type: point, position: [0, 2, 1], intensity: 3}]\n"
        "reference: {spp: 4}\n")
    reference_command(path, [], tmp_path / "refs", False)
    assert "rendered" in capsys.readouterr().out
    exr = tmp_path / "refs" / "tiny" / "reference.exr"
    mtime = exr.stat().st_mtime_ns

    def boom(*a, **k):
        raise AssertionError("rendered although the reference is current")

    monkeypatch.setattr(render_mod, "render_job", boom)
    reference_command(path, [], tmp_path / "refs", False)
    out = capsys.readouterr().out
    assert "up to date" in out and "nothing rendered" in out
    assert exr.stat().st_mtime_ns == mtime
