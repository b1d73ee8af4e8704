"""Running the stages in order: scene -> plan -> geometry -> camera -> visibility -> shading."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np

from renderlab.plan import Plan, Step, check_memory, make_plan

__all__ = ["Result", "render", "time_render"]


@dataclass(frozen=True)
class Result:
    """One rendered image and everything needed to explain it.

    Attributes
    ----------
    image : (H, W, 3) float32
        Linear RGB, background composited by coverage; depth cued when
        ``render.depth_cue`` is set (``color/depth_cue.py``).
    alpha : (H, W) float32
        Fraction of each pixel's samples that see a surface.
    depth : (H, W) float32
        Nearest view-space depth per pixel; +inf for background.
    object_id : (H, W) int32
        Scene object visible at the pixel's first sample; -1 for background.
    fragments : FragmentBuffer
    timings : dict of str to float
        Seconds per stage.
    plan : Plan
    stats : dict
        Counters from the stages (faces culled, polygons lit, ...).
    scene : Scene
    geometry : Geometry
    camera : CameraModel
    record : dict or None
        With ``render(record=True)`` (``renderlab explain``): ``front_mask`` ((nf,) bool or
        None, the back-face pre-pass) and, from a visibility method whose entry produces
        ``record``, what it recorded; None for a plain render.
    """

    image: np.ndarray
    alpha: np.ndarray
    depth: np.ndarray
    object_id: np.ndarray
    fragments: object
    timings: dict
    plan: Plan
    stats: dict
    scene: object
    geometry: object
    camera: object = field(repr=False, default=None)
    record: dict | None = field(repr=False, default=None)


class _Timer:
    def __init__(self):
        self.times: dict[str, float] = {}

    @contextmanager
    def __call__(self, stage: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.times[stage] = self.times.get(stage, 0.0) + time.perf_counter() - t0


def _method_inputs(method, plan, face_opacity) -> dict:
    """The keywords a visibility method gets: its options and the inputs it needs."""
    kwargs = {}
    if method.options is not None and method.name == plan.visibility:
        kwargs.update(dict(plan.visibility_options))
    if "face_opacity" in method.needs:
        kwargs["opacity"] = face_opacity if (face_opacity < 1).any() else None
    if "sample_pattern" in method.needs:
        kwargs["pattern"] = plan.sample_pattern
    if "coverage" in method.needs:
        kwargs["coverage"] = plan.coverage
    return kwargs


def _set_step(plan, stage: str, ran: bool, why: str):
    """The plan with ``stage``'s step replaced (or added before ``shading``)."""
    steps = list(plan.steps)
    for k, s in enumerate(steps):
        if s.stage == stage:
            steps[k] = Step(stage, ran, why)
            break
    else:
        at = next((k for k, s in enumerate(steps) if s.stage == "shading"), len(steps))
        steps.insert(at, Step(stage, ran, why))
    return replace(plan, steps=steps)


def render(scene, geometry=None, *, geometry_from: str | None = None,
           record: bool | dict = False, vertex_normals: bool | None = None) -> Result:
    """Render a validated scene.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
        From :func:`renderlab.load_scene` (or ``scene_from_dict``).
    geometry : Geometry, optional
        Already built for a scene with the same objects and materials (the same
        :func:`renderlab.scene.build.geometry_key`): the geometry stage is skipped and the
        plan says so. Sweeps pass it to points that differ only in methods, lights,
        camera or image. Its build warnings are not repeated.
    geometry_from : str, optional
        Where ``geometry`` was built, for the plan's geometry step (``"point
        shading=flat"``).
    record : bool or dict
        Record what the visibility method did (``Result.record``; ``renderlab explain``);
        a dict seeds the record with recording options (``{"row": 40}``: the scan-line's
        row). Off, nothing is recorded and nothing extra is computed.
    vertex_normals : bool, optional
        Build smooth objects' vertex normals: None as the plan decides (not when no
        shading method of the scene reads them), True always. A ``geometry`` built
        without them is rebuilt when this scene needs them.

    Returns
    -------
    Result

    Raises
    ------
    renderlab.errors.RenderlabError
        Unavailable features, unreadable meshes: one line naming the place and the fix.
    """
    from renderlab.culling import (cull_objects, describe_culling, outside_frustum,
                                   reachable_lights, seen_faces)
    from renderlab.raster.resolve import resolve_frame
    from renderlab.registry import SHADING, VISIBILITY
    from renderlab.scene.build import build_geometry_report, describe_sources
    from renderlab.scene.camera import camera_from_config, fit_to_geometry
    from renderlab.scene.lights import light_table, material_table
    from renderlab.shading.stage import shade
    from renderlab.shadows import prepare_shadows
    from renderlab.shadows.stage import check_map_memory
    from renderlab.visibility.backface import front_facing

    timer = _Timer()
    stats: dict = {}
    with timer("plan"):
        plan = make_plan(scene)
        check_memory(plan.memory)  # refuse, before any image buffer, what would not fit
        check_map_memory(scene)
    normals = plan.vertex_normals or bool(vertex_normals)
    if geometry is not None and normals and not getattr(geometry, "vertex_normals", True):
        geometry = None                 # built for a flat-shaded point: rebuild with them
    if geometry is None:
        sources: list = []
        with timer("geometry"):
            geometry, warnings = build_geometry_report(scene, scene.base_dir,
                                                       vertex_normals=normals,
                                                       sources=sources)
        plan = _set_step(plan, "geometry", True,
                         f"{len(scene.objects)} object(s): {describe_sources(sources)}"
                         if sources else f"{len(scene.objects)} object(s)")
    else:
        if len(geometry.object_names) != len(scene.objects):
            raise ValueError("render(geometry=...): built for a scene with "
                             f"{len(geometry.object_names)} objects, this one has "
                             f"{len(scene.objects)}")
        warnings = []
        plan = replace(plan, steps=[
            Step("geometry", False, f"reused: built for {geometry_from or 'an earlier render'} "
                                    f"(same objects and materials)")
            if s.stage == "geometry" else s for s in plan.steps])
    stats["warnings"] = list(warnings)
    if scene.mesh_scene is not None:    # a mesh file's default scene: why it looks so
        stats["mesh_scene"] = scene.mesh_scene
    stats["faces"] = int(geometry.n_faces)
    stats["degenerate_faces_dropped"] = int(geometry.degenerate_faces)
    w, h = scene.image.width, scene.image.height
    with timer("camera"):
        cam, sphere = fit_to_geometry(scene.camera, geometry, w, h)
        camera = camera_from_config(cam if sphere is None else cam.model_copy(
            update={"fit": False}), w, h)
    if sphere is not None:
        stats["camera_fit"] = {"centre": [float(x) for x in sphere[0]],
                               "radius": float(sphere[1]), "origin": list(cam.origin),
                               "target": list(cam.target), "near": cam.near, "far": cam.far,
                               **({"height": cam.height} if cam.type == "orthographic" else {})}
    materials = material_table(scene.materials, geometry.material_names)
    face_opacity = materials.opacity[geometry.face_material]
    with timer("frustum"):
        outside_why: list = []
        outside = outside_frustum(geometry, camera, outside_why)
        stats["objects_outside_frustum"] = [name for name, _ in outside_why]
    plan = _set_step(plan, "frustum", True, (
        "bounding spheres wholly outside the view frustum, dropped before rasterization: "
        + ", ".join(f"{name} (beyond the {side} plane)" for name, side in outside_why))
        if outside.any() else
        f"every object's bounding sphere meets the view frustum ({len(outside)} kept)")
    with timer("backface"):
        reasons: list = []
        culled = cull_objects(geometry, camera.eye, plan.culling, camera,
                              np.array([scene.materials[o.material].opacity < 1
                                        for o in scene.objects]), reasons)
        if culled.any():
            front_mask = front_facing(geometry, camera) | ~culled[geometry.face_object]
            stats["faces_culled"] = int((~front_mask).sum())
        else:
            front_mask = None
            stats["faces_culled"] = 0
        stats["objects_culled"] = [geometry.object_names[i] for i in np.flatnonzero(culled)]
        if outside.any():
            inside = ~outside[geometry.face_object]
            front_mask = inside if front_mask is None else front_mask & inside
            stats["faces_outside_frustum"] = int((~inside).sum())
    if plan.culling == "auto":
        plan = _set_step(plan, "backface", bool(culled.any()),
                         "auto (closed, opaque meshes seen from outside): "
                         + describe_culling(reasons))
    method = VISIBILITY[plan.visibility_run]
    recorded = None
    if record is not False and record is not None:
        recorded = {**(record if isinstance(record, dict) else {}), "front_mask": front_mask}
    inputs = _method_inputs(method, plan, face_opacity)
    if recorded is not None and "record" in method.produces:
        inputs["record"] = recorded
    with timer("visibility"):
        fragments = method(geometry, camera, front_mask, plan.samples, **inputs)
    stats["visibility"] = dict(fragments.stats)
    with timer("lights"):   # the faces some sample sees: only they are ever lit
        dropped: list = []
        keep = reachable_lights(scene.lights, geometry, camera, seen_faces(fragments,
                                                                          geometry), dropped)
        lights = light_table([light for light, k in zip(scene.lights, keep) if k])
        stats["lights_dropped"] = [{"light": f"lights[{i}]", "type": t, "why": why}
                                   for i, t, why in dropped]
    n_direct = sum(light.type != "ambient" for light in scene.lights)
    if n_direct:
        plan = _set_step(plan, "lights", n_direct > len(dropped), (
            f"dropped {len(dropped)} of {n_direct} direct light(s) (no pixel changes): "
            + "; ".join(f"lights[{i}] ({t}): {why}" for i, t, why in dropped))
            if dropped else f"all {n_direct} direct light(s) may reach a visible face")
    shadows, ran, why = prepare_shadows(scene, geometry, materials, keep, dropped,
                                        plan.object_shading)
    plan = _set_step(plan, "shadows", ran, why)
    with timer("shading"):
        stats["shading"] = {}
        rgb, alpha = shade(fragments, geometry, camera, materials, lights, plan.specular,
                           plan.object_shading, stats["shading"],
                           {name: getattr(scene.render, name) for name in plan.shading_methods
                            if SHADING[name].options is not None}, shadows)
    if shadows is not None:  # the fractions' own time, apart from the shading they cause
        timer.times["shading"] -= shadows.seconds
        timer.times["shadows"] = shadows.seconds
        stats["shadows"] = shadows.stats
    with timer("composite"):
        # the image goes over the shading's buffer unless something besides this frame
        # (a shading method's cache, say) still holds it: getrefcount's own argument and
        # this frame's name are the two references of a buffer nothing else holds
        mine = sys.getrefcount(rgb) <= 2
        frame = resolve_frame(fragments, rgb, geometry.face_object, scene.image.background,
                              alpha, out=mine)
        del rgb
        image, depth, object_id = frame.image, frame.depth, frame.object_id
        alpha = frame.alpha if alpha is None else alpha
    counts = (frame.bad, frame.bad_depth)
    if scene.render.depth_cue is not None:  # the plan's depth_cue step; skipped when unset
        from renderlab.color.depth_cue import apply_depth_cue

        with timer("depth_cue"):  # in place: the image is this render's own
            image = apply_depth_cue(image, depth, scene.image.background, scene.render.depth_cue,
                                    out=image)
        counts = None
    _refuse_nonfinite(image, alpha, depth, object_id, counts)
    return Result(image=image, alpha=alpha, depth=depth, object_id=object_id,
                  fragments=fragments, timings=timer.times, plan=plan, stats=stats,
                  scene=scene, geometry=geometry, camera=camera, record=recorded)


# --------------------------------------------------------------------------- output guard
def _refuse_nonfinite(image, alpha, depth, object_id, counts=None) -> None:
    """The last check before any file is written: no NaN or Inf pixel leaves the pipeline.

    ``counts``: ``(bad, bad_depth)`` of :func:`renderlab.raster.resolve.nonfinite_counts`
    over these very arrays when already counted (the resolve pass counts them); else they
    are counted here.

    The loader bounds every scene number (``TOL.max_magnitude``), but products of bright
    lights, large coefficients and small attenuations can still pass float32's 3.4e38, and
    a light on a surface (d = 0) can give 0 / 0. Background depth is +inf by convention.
    """
    from renderlab.errors import RenderlabError
    from renderlab.raster.resolve import nonfinite_counts

    bad, bad_depth = (nonfinite_counts(image, alpha, depth, object_id) if counts is None
                      else counts)
    if not bad and not bad_depth:
        return
    nan = int(np.isnan(image).any(axis=-1).sum())
    if bad:
        raise RenderlabError(
            f"render: {bad} pixels came out non-finite ({nan} NaN, {bad - nan} beyond "
            f"float32's 3.4e38); nothing was written. Likely cause: lights too bright for "
            f"float32 images (intensity x material coefficient / attenuation, where a small "
            f"a0 + a1 d + a2 d^2 divides), or a point light lying on a surface (d = 0): "
            f"lower the intensities or coefficients, raise the attenuation, move the light")
    raise RenderlabError(
        f"render: {bad_depth} covered pixels have a non-finite depth; nothing was written. "
        f"Likely cause: coordinates too large for float32 depth (3.4e38): scale the scene down")


def time_render(scene, repeat: int | None = None, **render_kwargs):
    """Render ``scene`` warm, ``repeat`` times timed after one untimed call.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
    repeat : int, optional
        Timed renders after the first (default :data:`renderlab.timing.DEFAULT_REPEAT`;
        0: render once, ``RenderTiming.render`` is None).
    **render_kwargs
        For :func:`renderlab.render` (``geometry``, ``geometry_from``, ...); the same in
        every call.

    Returns
    -------
    result : renderlab.pipeline.Result
        The last render (every call renders the same image).
    timing : renderlab.timing.RenderTiming
        Measured as :mod:`renderlab.timing` says every figure is.
    """
    from renderlab.timing import DEFAULT_REPEAT, RenderTiming, Spread, measure, threads, time_call

    repeat = DEFAULT_REPEAT if repeat is None else repeat
    results = []

    def once():
        r = render(scene, **render_kwargs)
        results.append(r.timings)
        return r

    if repeat <= 0:
        result, first = time_call(once)
        return result, RenderTiming(None, {}, first, None, threads())
    result, spread, first = measure(once, repeat=repeat, warmup=1)
    timed = results[1:]
    stages = {}
    for name in timed[-1]:
        vals = [t.get(name, 0.0) for t in timed]
        stages[name] = Spread(tuple(vals))
    return result, RenderTiming(spread, stages, first or 0.0, None, threads())
