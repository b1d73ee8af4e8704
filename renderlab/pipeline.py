"""Running the stages in order: scene -> plan -> geometry -> camera -> visibility -> shading."""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from renderlab.plan import Plan, make_plan

__all__ = ["Result", "render"]


@dataclass(frozen=True)
class Result:
    """One rendered image and everything needed to explain it.

    Attributes
    ----------
    image : (H, W, 3) float32
        Linear RGB, background composited by coverage.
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


def _shade(fragments, geometry, camera, materials, lights, scene, plan, stats):
    from renderlab.raster.fragments import FragmentBuffer
    from renderlab.shading import METHODS as SHADING

    counters = stats.setdefault("shading", {})
    if len(plan.shading_methods) == 1:
        return SHADING[plan.shading_methods[0]](fragments, geometry, camera, materials,
                                                 lights, plan.specular, stats=counters)
    # Per-object shading overrides: each method shades only its own objects' fragments.
    face_method = np.array([o.shading or plan.shading for o in scene.objects])[geometry.face_object]
    rgb = np.zeros(fragments.prim.shape[:2] + (3,), np.float32)
    for method in plan.shading_methods:
        mine = fragments.prim >= 0
        mine[mine] = face_method[fragments.prim[mine]] == method
        part = FragmentBuffer(prim=np.where(mine, fragments.prim, -1).astype(np.int32),
                              depth=fragments.depth, bary=fragments.bary,
                              offsets=fragments.offsets)
        mine_stats: dict = {}
        rgb += SHADING[method](part, geometry, camera, materials, lights, plan.specular,
                               stats=mine_stats)
        counters[method] = mine_stats
    return rgb


def render(scene) -> Result:
    """Render a validated scene.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
        From :func:`renderlab.load_scene` (or ``scene_from_dict``).

    Returns
    -------
    Result

    Raises
    ------
    renderlab.errors.RenderlabError
        Unavailable features, unreadable meshes: one line naming the place and the fix.
    """
    from renderlab.config.loader import scene_dir
    from renderlab.culling import cull_objects
    from renderlab.raster.composite import resolve
    from renderlab.scene.build import build_geometry_report
    from renderlab.scene.camera import camera_from_config
    from renderlab.scene.lights import light_table, material_table
    from renderlab.visibility import METHODS as VISIBILITY
    from renderlab.visibility.backface import front_facing

    timer = _Timer()
    stats: dict = {}
    with timer("plan"):
        plan = make_plan(scene)
    with timer("geometry"):
        geometry, warnings = build_geometry_report(scene, scene_dir(scene))
    stats["warnings"] = list(warnings)
    stats["faces"] = int(geometry.n_faces)
    stats["degenerate_faces_dropped"] = int(geometry.degenerate_faces)
    w, h = scene.image.width, scene.image.height
    with timer("camera"):
        camera = camera_from_config(scene.camera, w, h)
    with timer("backface"):
        if plan.visibility == "backface_only":
            culled = np.ones(len(geometry.object_names), bool)
        else:
            opacity = np.array([scene.materials[o.material].opacity for o in scene.objects])
            culled = cull_objects(geometry, camera.eye, plan.culling, camera, opacity < 1)
        if culled.any():
            front_mask = front_facing(geometry, camera) | ~culled[geometry.face_object]
            stats["faces_culled"] = int((~front_mask).sum())
        else:
            front_mask = None
            stats["faces_culled"] = 0
        stats["objects_culled"] = [geometry.object_names[i] for i in np.flatnonzero(culled)]
    materials = material_table(scene.materials, geometry.material_names)
    lights = light_table(scene.lights)
    method, options = plan.visibility, {}
    if method == "depth_sort":
        options["split"] = scene.render.depth_sort.split
    elif method == "abuffer":
        opacity = materials.opacity[geometry.face_material]
        if (opacity < 1).any():
            options["opacity"] = opacity
        elif plan.samples == 1:
            method = "zbuffer"  # the plan's "reduces to the depth buffer": same image, less work
    with timer("visibility"):
        fragments = VISIBILITY[method](geometry, camera, front_mask, plan.samples, **options)
    stats["visibility"] = dict(fragments.stats)
    with timer("shading"):
        if method == "abuffer":
            from renderlab.shading.abuffer_resolve import composite

            def shade(frags, *args, **kwargs):
                return _shade(frags, geometry, camera, materials, lights, scene, plan, stats)

            rgb, alpha = composite(fragments, geometry, camera, materials, lights,
                                   plan.specular, shade)
        else:
            rgb = _shade(fragments, geometry, camera, materials, lights, scene, plan, stats)
            alpha = None
    with timer("composite"):
        image, coverage, depth, object_id = resolve(
            fragments, rgb, geometry.face_object, scene.image.background, alpha)
        alpha = coverage if alpha is None else alpha
    return Result(image=image, alpha=alpha, depth=depth, object_id=object_id,
                  fragments=fragments, timings=timer.times, plan=plan, stats=stats,
                  scene=scene, geometry=geometry, camera=camera)
