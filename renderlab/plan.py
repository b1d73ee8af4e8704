"""What a scene needs: which stages run, which are skipped and why.

The plan is decided from the validated scene alone, before any geometry is built, so an
unavailable feature stops the run at once with a one-line error, never silently.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from renderlab.errors import NotAvailableYet, RenderlabError
from renderlab.registry import SHADING, VISIBILITY

__all__ = ["Plan", "Step", "make_plan", "MemoryEstimate", "estimate_memory",
           "explain_memory", "available_memory", "check_memory"]


@dataclass(frozen=True)
class Step:
    stage: str
    ran: bool
    why: str

    def as_dict(self) -> dict:
        return {"stage": self.stage, "ran": self.ran, "why": self.why}


@dataclass(frozen=True)
class Plan:
    """Method choices and the stages a scene needs.

    Attributes
    ----------
    visibility, shading, specular : str
        Resolved method names (``shading`` is the scene default; objects may override it).
    visibility_run : str
        The visibility method that runs: ``visibility``, or the method its registry entry
        names as ``equivalent`` when the scene needs nothing more (the step says why).
    visibility_options : MethodOptions or None
        ``render.<visibility>``, the options of the method asked for.
    object_shading : tuple of str
        The shading method of each object, in scene order.
    shading_methods : tuple of str
        Every shading method some object uses.
    culling : str
        ``render.backface_culling`` as given (auto / on / off), or ``on`` for a method whose
        ``needs`` has ``culling`` (back-face detection is the method). Per-object decisions
        for auto are made once geometry exists (closedness, the eye's position).
    transparent : bool
        Some object's material has opacity < 1.
    vertex_normals : bool
        Some object's shading method reads vertex normals (its registry entry ``needs``
        ``vertex_normals``); when none does, the geometry build skips them.
    diffuse_only : tuple of str
        Materials in use with ks = 0: the shading kernels skip the specular term (the
        reflection vector and the power) for their faces.
    samples : int
    sample_pattern : str
        ``render.sample_pattern`` (grid, stratified, halton).
    coverage : str
        ``render.coverage`` (samples, exact).
    formats : tuple of str
    steps : list of Step
        Stages in order, each ran or skipped with its reason.
    """

    visibility: str
    shading: str
    shading_methods: tuple
    specular: str
    culling: str
    samples: int
    formats: tuple
    steps: list = field(default_factory=list)
    visibility_run: str = ""
    visibility_options: object = None
    object_shading: tuple = ()
    transparent: bool = False
    vertex_normals: bool = True
    diffuse_only: tuple = ()
    sample_pattern: str = "grid"
    coverage: str = "samples"
    memory: object = None  # MemoryEstimate: the image buffers' peak (the "memory" step)

    def as_dict(self) -> dict:
        return {
            "visibility": self.visibility, "visibility_run": self.visibility_run,
            "shading": self.shading,
            "shading_methods": list(self.shading_methods), "specular": self.specular,
            "backface_culling": self.culling, "samples": self.samples,
            "sample_pattern": self.sample_pattern, "coverage": self.coverage,
            "formats": list(self.formats), "vertex_normals": self.vertex_normals,
            "diffuse_only": list(self.diffuse_only),
            "steps": [s.as_dict() for s in self.steps],
            "memory": self.memory.as_dict() if self.memory is not None else None,
        }


def _check_method(registry, name: str, where: str) -> None:
    if name not in registry:
        raise NotAvailableYet(f"{where}: {name}")


def _transparent(scene) -> bool:
    return any(scene.materials[o.material].opacity < 1.0 for o in scene.objects)


def _check_available(scene) -> None:
    r = scene.render
    _check_method(VISIBILITY, r.visibility, "render.visibility")
    for i, obj in enumerate(scene.objects):
        _check_method(SHADING, obj.shading or r.shading,
                      f"objects[{i}].shading" if obj.shading else "render.shading")
    if "tiff_cmyk" in scene.output.formats and scene.output.color_model != "cmyk":
        raise RenderlabError("output.formats: tiff_cmyk needs output.color_model: cmyk (it is "
                             f"{scene.output.color_model}); set it, or drop tiff_cmyk")
    if scene.output.color_model == "cmyk" and "tiff_cmyk" not in scene.output.formats:
        raise RenderlabError("output.color_model: cmyk is written as output.formats: tiff_cmyk "
                             "(image.tif and ink_c..ink_k.png), which is not listed; add it, "
                             "e.g. formats: [png, tiff_cmyk], or set color_model: rgb")
    if scene.sweep:
        # one scene, one image: the points are jobs of their own (config/sweep.py)
        axes = " x ".join(f"{k} ({len(v)})" for k, v in scene.sweep.items())
        where = _shown_path(scene.source)
        raise RenderlabError(
            f"sweep: the scene is a sweep ({axes}); render every point with `renderlab "
            f"sweep {where}`, or one point with overrides, e.g. `renderlab render {where} "
            f"sweep=null {next(iter(scene.sweep))}=...`")
    needs = VISIBILITY[r.visibility].needs
    if r.coverage != "samples" and "coverage" not in needs:
        able = " or ".join(m.name for m in VISIBILITY.values() if "coverage" in m.needs)
        raise RenderlabError(f"render.coverage: {r.coverage} needs render.visibility: {able} "
                             f"(it is {r.visibility}); set it, or coverage: samples")
    if r.sample_pattern != "grid" and "sample_pattern" not in needs:
        raise RenderlabError(f"render.sample_pattern: {r.sample_pattern}: render.visibility: "
                             f"{r.visibility} samples the grid only; set sample_pattern: grid")
    if "face_opacity" not in needs and _transparent(scene):
        able = [m.name for m in VISIBILITY.values() if "face_opacity" in m.needs]
        used = {o.material for o in scene.objects}
        for name in sorted(used):
            if scene.materials[name].opacity < 1.0:
                raise RenderlabError(
                    f"materials.{name}.opacity: {scene.materials[name].opacity} < 1 needs "
                    f"render.visibility: {' or '.join(able)} (only the A-buffer composites "
                    f"transparent surfaces); set it, or make the material opaque")


def _fit_note(fit) -> str:
    if not fit:
        return ""
    what = "every object" if fit is True else ", ".join(fit)
    return (f", camera.fit: framed on the bounding sphere of {what} (direction and field of "
            f"view kept)")


def _shown_path(source) -> str:
    """The scene file as a user would type it: relative to the cwd when inside it."""
    if source is None:
        return "SCENE.yaml"
    try:
        return str(source.relative_to(Path.cwd()))
    except ValueError:
        return str(source)


def _visibility_run(scene) -> tuple[str, str]:
    """The visibility method that runs, and the plan's note on it."""
    r = scene.render
    method = VISIBILITY[r.visibility]
    options = getattr(r, method.name) if method.options is not None else None
    if "fragment_lists" not in method.produces:
        return method.name, method.describe(options)
    transparent = _transparent(scene)
    exact = r.coverage == "exact"
    if method.equivalent and not transparent and r.samples == 1 and not exact:
        return method.equivalent, (
            f"{method.name}: no transparency and samples 1, so it reduces to the "
            f"{VISIBILITY[method.equivalent].title} (identical image)")
    return method.name, f"{method.name}: {r.samples} sample(s) per pixel" + (
        ", transparent surfaces composited in depth order" if transparent else "") + (
        ", coverage: exact (each fragment's area clipped to its pixel)" if exact else "")


def _shadow_step(scene) -> Step:
    """Which lights cast shadows, and how (settled after visibility: see
    :func:`renderlab.shadows.prepare_shadows`)."""
    modes = [(f"lights[{i}]", light.shadows or scene.render.shadows)
             for i, light in enumerate(scene.lights) if light.type != "ambient"]
    shadowed = [f"{label} by {'shadow rays' if mode == 'ray' else 'shadow maps'}"
                for label, mode in modes if mode != "none"]
    ao = scene.render.ambient_occlusion
    if ao is not None:
        shadowed.append(f"the ambient term by {ao.rays} hemisphere ray(s) a sample")
    if not shadowed:
        return Step("shadows", False, "none: the course's local model casts no shadows")
    return Step("shadows", True, ", ".join(shadowed) + " (lights that cannot be shadowed "
                                                      "are skipped after visibility)")


def make_plan(scene) -> Plan:
    """Decide the stages of a render of ``scene``.

    Raises
    ------
    NotAvailableYet
        When the scene asks for a method whose issue has not landed.
    RenderlabError
        A combination the methods cannot render (transparency without the A-buffer, CMYK
        without its TIFF), or a scene with a ``sweep:`` (its points are separate renders:
        ``renderlab sweep``, :func:`renderlab.config.sweep.sweep_points`).
    """
    _check_available(scene)
    r = scene.render
    object_shading = tuple(o.shading or r.shading for o in scene.objects)
    methods = tuple(sorted(set(object_shading)))
    culls = "culling" in VISIBILITY[r.visibility].needs
    culling = "on" if culls else r.backface_culling
    run, note = _visibility_run(scene)
    smooth = [o.name or f"object{i}" for i, o in enumerate(scene.objects) if o.smooth]
    readers = [m for m in methods if "vertex_normals" in SHADING[m].needs]
    if not smooth:
        normals_step = Step("vertex_normals", False, "no smooth object (faceted objects "
                                                     "carry their polygons' normals)")
    elif readers:
        normals_step = Step("vertex_normals", True, f"{', '.join(readers)} shading reads "
                                                    f"them: {_names(smooth)}")
    else:
        normals_step = Step("vertex_normals", False, (
            f"{', '.join(methods)} shading reads none: not computed for the smooth "
            f"object(s) {_names(smooth)} (identical image)"))
    steps = [Step("geometry", True, f"{len(scene.objects)} object(s)"), normals_step,
             Step("camera", True, scene.camera.type + _fit_note(scene.camera.fit)),
             Step("frustum", True, "objects' bounding spheres against the view frustum "
                                   "(decided once geometry and camera exist)")]
    if culls:
        steps.append(Step("backface", True, f"{r.visibility}: culling is the whole method"))
    elif r.backface_culling == "off":
        steps.append(Step("backface", False, "backface_culling: off"))
    elif r.backface_culling == "on":
        steps.append(Step("backface", True, "backface_culling: on (every object)"))
    else:
        steps.append(Step("backface", True,
                          "auto: closed meshes seen from outside (decided per object)"))
    steps.append(Step("visibility", True, note))
    steps.append(Step("shading", True, ", ".join(methods)))
    kinds = {light.type for light in scene.lights}
    if "ambient" not in kinds:
        steps.append(Step("ambient", False, "no ambient light"))
    if not kinds & {"point", "directional", "area"}:
        steps.append(Step("direct", False, "no point or directional light"))
    if kinds & {"point", "directional", "area"}:
        steps.append(Step("lights", True, "each direct light tested against the faces "
                                          "the image sees (decided after visibility)"))
    steps.append(_shadow_step(scene))
    used = sorted({o.material for o in scene.objects})
    flat = tuple(m for m in used if max(scene.materials[m].ks) == 0)
    if used and len(flat) == len(used):
        steps.append(Step("specular", False, "every material has ks = 0"))
    elif flat:
        late = " (fast_phong still evaluates it, weighted by ks = 0)" if (
            "fast_phong" in methods) else ""
        steps.append(Step("specular", True, (
            f"{r.specular}, except materials {', '.join(flat)} (ks = 0): their faces are "
            f"lit diffuse only, no reflection vector or power evaluated{late} "
            f"(identical image)")))
    cue = r.depth_cue
    steps.append(Step("depth_cue", True, f"near {cue.near:g} -> far {cue.far:g}: intensity "
                      f"factor {cue.max:g} -> {cue.min:g}, blended toward the background")
                 if cue is not None else Step("depth_cue", False, "render.depth_cue not set"))
    memory = estimate_memory(scene, run, object_shading)
    steps.append(Step("memory", True, memory.describe()))
    for fmt in ("png", "exr", "tiff_cmyk"):
        steps.append(Step(f"write_{fmt}", fmt in scene.output.formats,
                          "requested" if fmt in scene.output.formats else "not in output.formats"))
    return Plan(visibility=r.visibility, shading=r.shading, shading_methods=methods,
                specular=r.specular, culling=culling, samples=r.samples,
                sample_pattern=r.sample_pattern, coverage=r.coverage,
                formats=tuple(scene.output.formats), steps=steps, visibility_run=run,
                visibility_options=(getattr(r, r.visibility)
                                    if VISIBILITY[r.visibility].options is not None else None),
                object_shading=object_shading, transparent=_transparent(scene),
                vertex_normals=bool(readers) or not smooth, diffuse_only=flat, memory=memory)


def _names(xs, limit=6) -> str:
    return ", ".join(xs[:limit]) + (f" and {len(xs) - limit} more" if len(xs) > limit else "")


# --------------------------------------------------------------------------- memory
# The image-sized buffers each stage holds at its peak, in bytes per pixel (P = W * H) and
# per sample (N = P * S), read off the code that allocates them. Geometry, the per-triangle
# tables and the libraries (about 250 MB) are not counted: they do not grow with the image.
_FRAGMENTS = 16      # FragmentBuffer: prim int32 4 + depth float32 4 + bary 2 x float32 8 /sample
_RGB = 12            # (H, W, 3) float32 shaded colour /pixel
_RESOLVED = 24       # resolve: image 12 (written over the shading's colour) + alpha 4 +
#                      depth 4 + object id 4 /pixel
_FINITE = 5          # pipeline._refuse_nonfinite: isfinite (H, W, 3) bool 3 + reductions 2
_BY_OBJECT = 6       # shading, several methods: mask 1 + covered ids 4 + compare 1 /sample,
#                      plus 4 per character of the longest method name (numpy str array)
_LIST_PIXEL = 40     # A-buffer build: counts, start, cursor, new start, kept, int64 /pixel
_LIST_FRAGMENT = 48  # build (tri 4, z 8, mask 8) + keep 1 + compacted copy 20 + face 4, rounded
_AREA = 8            # coverage: exact, frag_area float64 /fragment
_LIST_KEPT = (8, 24)  # what stays: pixel_start 8 /pixel; tri, face 4 + 4, z 8, mask 8 /fragment
_LAYER = 40          # composite, per layer and sample: ids 4 + weight 8 + stacked prim, depth,
#                      bary 16 (each layer's fragments_from_ids writes into them) + colour 12
_WRITE = {"png": 7, "exr": 1, "tiff_cmyk": 10}  # png: codes 3 + Pillow's 4-byte pixels;
#   exr: written from the image itself (OpenEXR's chunk buffers); tiff: inks 4 + Pillow 4 +
#   one separation 1 + its Pillow copy 1
_SHADOW_SAMPLE = 100  # shadows, per covered sample of the buffer being shaded: point, face
#                      and shading normal 3 x 24, face and object 8, own-object flag 1,
#                      visible fraction 8, its flat index 8 (renderlab/shadows/stage.py)
_SHADOW_PIXEL = 40   # and per pixel: the colour taken out float64 x 3 24, the touched flag 1,
#                      a one-sample prim int32 4 and its shaded colour float32 x 3 12 (rounded)
_EMISSION = 12       # emission, per pixel of the buffer being shaded: its float32 colour, when
#                      the shading's own cannot be written over
_FIXED = 48 << 20    # not per pixel: bands of rows converted at a time (inks, float64 sRGB),
#                      encoder and chunk buffers, the kernels' per-thread scratch
# explain (renderlab/explain/) renders the scene again with recording on and keeps that result
# (its buffers, as a finished render holds them: the "write" stage less the encoder) while it
# draws; the shading figure renders flat, Gouraud and Phong, keeping their images, and a
# stand-in reference (Phong at 16 samples) when no Mitsuba reference is cached.
_EXPLAIN_IMAGES = 48     # flat, Gouraud, Phong images 3 x 12 + the reference's 12 /pixel
_EXPLAIN_FIGURES = 256   # drawing a figure: the error maps 3 x 8, float64 differences 48, sRGB
#                          codes 3 per panel, and matplotlib's RGBA resampling of each
#                          full-size panel (measured 150-220 bytes/pixel above the held result)
_STAND_IN_SAMPLES = 16   # renderlab.explain.shading.STAND_IN_SAMPLES
#: A render may use this fraction of the memory available (the rest: the system, others).
MEMORY_HEADROOM = 0.9


def _gb(n: float) -> str:
    return f"{n / 1e9:.2f} GB" if n >= 1e8 else f"{n / 1e6:.1f} MB"


@dataclass(frozen=True)
class MemoryEstimate:
    """The image-sized memory a render allocates, estimated from the plan before any of it.

    Attributes
    ----------
    bytes : int
        The peak over the stages.
    stage : str
        The stage of the peak.
    stages : dict of str to int
        Each stage's peak.
    width, height, samples : int
    layers : int
        Fragment-list layers assumed (A-buffer: 1 + 2 per transparent object; else 0).
    fixed : int
        The part that does not grow with the image (bands, encoders, per-thread scratch).

    A job that also draws the explain figures adds their stage with :meth:`with_stage`
    (``"explain"``, :func:`explain_memory`).
    """

    bytes: int
    stage: str
    stages: dict
    width: int
    height: int
    samples: int
    layers: int = 0
    fixed: int = _FIXED

    @property
    def per_pixel(self) -> float:
        """Bytes per pixel at the peak, without the fixed part (``fixed``)."""
        return (self.bytes - self.fixed) / max(1, self.width * self.height)

    def with_stage(self, stage: str, nbytes: int) -> "MemoryEstimate":
        """This estimate with one more stage (run after the render's, which it does not
        overlap): the peak is the larger of the two."""
        stages = {**self.stages, stage: int(nbytes)}
        peak = max(stages, key=stages.get)
        return MemoryEstimate(bytes=int(stages[peak]), stage=peak, stages=stages,
                              width=self.width, height=self.height, samples=self.samples,
                              layers=self.layers, fixed=self.fixed)

    def describe(self) -> str:
        lists = (f", fragment lists at {self.layers} layer(s) per pixel" if self.layers else "")
        return (f"about {_gb(self.bytes)} of image buffers at the peak ({self.stage}): "
                f"{self.per_pixel:.0f} bytes/pixel for {self.width}x{self.height}, "
                f"{self.samples} sample(s){lists}; geometry not counted")

    def as_dict(self) -> dict:
        return {"bytes": int(self.bytes), "bytes_per_pixel": round(self.per_pixel, 1),
                "peak_stage": self.stage, "stages": {k: int(v) for k, v in self.stages.items()},
                "fixed_bytes": int(self.fixed), "layers_assumed": self.layers}


def _shadowed(scene) -> bool:
    """Some light casts shadows, or the ambient term is occluded."""
    return scene.render.ambient_occlusion is not None or any(
        (light.shadows or scene.render.shadows) != "none"
        for light in scene.lights if light.type != "ambient")


def estimate_memory(scene, visibility_run: str, object_shading) -> MemoryEstimate:
    """Bytes of image-sized buffers the render of ``scene`` holds at its peak.

    Each stage's peak is the buffers it allocates plus those held from the stages before,
    in bytes per pixel (P = width x height) and per sample (N = P x samples), read off the
    code that allocates them (the constants above), plus a fixed 48 MiB. The buffers held
    from visibility on are the fragment buffer, 16 bytes/sample (primitive int32 4, depth
    float32 4, barycentrics 2 x float32 8), and, for the A-buffer, its fragment lists:
    ``pixel_start`` int64 8 bytes/pixel, and per layer and pixel 24 bytes (triangle int32 4,
    face int32 4, depth float64 8, coverage mask uint64 8). The A-buffer assumes
    1 + 2 x (transparent objects) layers, one more with ``render.coverage: exact`` (its
    lists also hold the fragments between the samples; counted in the shading stage too, an
    overestimate there), whose fragments also hold their area, float64 8 bytes.
    Its shading stage (the peak with transparency)
    holds, besides those, the sample ids 4 bytes/sample, per layer and sample 40 bytes (ids
    int32 4, weight float64 8, the stacked fragments 16, colour float32 x 3 12; plus the
    object-id terms when objects use several shading methods), and
    the composited colour and alpha 12 + 4 bytes/pixel. With shadows or ambient occlusion
    the shading stage also holds, for the buffer it shades (one layer at a time), 100
    bytes per sample and 40 per pixel (``_SHADOW_SAMPLE``, ``_SHADOW_PIXEL``); the BVH and
    the shadow maps are not counted here (the maps are checked against memory on their
    own, :func:`renderlab.shadows.stage.check_map_memory`). A material's emission adds 12
    bytes per pixel there (``_EMISSION``). The resolve writes the image over the shading's
    colour, and the depth cue works in place.
    """
    w, h, S = scene.image.width, scene.image.height, scene.render.samples
    P = w * h
    N = P * S
    method = VISIBILITY[visibility_run]
    frags = _FRAGMENTS * N
    ids = method.scratch_bytes * N   # the method's own scratch: ids per sample, or none
    layers = 0
    built = kept = 0
    if "fragment_lists" in method.produces:
        layers = 1 + 2 * sum(scene.materials[o.material].opacity < 1.0 for o in scene.objects)
        exact = scene.render.coverage == "exact"
        layers += exact
        built = (_LIST_PIXEL + _LIST_FRAGMENT * layers) * P
        kept = (_LIST_KEPT[0] + (_LIST_KEPT[1] + _AREA * exact) * layers) * P
    names = set(object_shading)
    by_object = (_BY_OBJECT + 4 * max(map(len, names))) if len(names) > 1 else 0
    rgb = _RGB * (2 if len(names) > 1 else 1)        # several methods: the sum + one's result
    held = frags + kept
    if layers:
        shading = held + 4 * N + (_LAYER + by_object) * layers * N + (rgb + 4) * P
    else:
        shading = held + by_object * N + rgb * P
    if _shadowed(scene):  # one buffer (one layer) at a time
        shading += _SHADOW_SAMPLE * N + _SHADOW_PIXEL * P
    if any(max(m.emission) > 0 for m in scene.materials.values()):
        shading += _EMISSION * P
    stages = {"visibility": frags + ids + built, "shading": shading,
              "composite": held + (_RESOLVED + _FINITE + 4 * bool(layers)) * P}
    if scene.render.depth_cue is not None:  # in place
        stages["depth_cue"] = held + _RESOLVED * P
    writing = max((_WRITE.get(f, 0) for f in scene.output.formats), default=0)
    stages["write"] = held + (_RESOLVED + writing) * P
    stages = {k: v + _FIXED for k, v in stages.items()}
    stage = max(stages, key=stages.get)
    return MemoryEstimate(bytes=int(stages[stage]), stage=stage, stages=stages, width=w,
                          height=h, samples=S, layers=layers, fixed=_FIXED)


def explain_memory(scene) -> int:
    """Bytes the explain figures of ``scene`` hold at their peak (``renderlab.explain``).

    The recorded render's own peak; then that render's buffers held (its "write" stage less
    the encoder) while the shading figure renders each method and a stand-in reference at
    16 samples (the larger of the two renders' peaks), keeping four images (48
    bytes/pixel); then, drawing the figures, 256 bytes/pixel more.
    """
    render = make_plan(scene).memory
    P = scene.image.width * scene.image.height
    writing = max((_WRITE.get(f, 0) for f in scene.output.formats), default=0)
    held = render.stages["write"] - writing * P
    objects = [o.model_copy(update={"shading": None}) for o in scene.objects]
    stand_in = scene.model_copy(update={"objects": objects, "render": scene.render.model_copy(
        update={"shading": "phong", "samples": _STAND_IN_SAMPLES})})
    second = estimate_memory(stand_in, _visibility_run(stand_in)[0],
                             ("phong",) * len(objects)).bytes
    shading = held + _EXPLAIN_IMAGES * P + max(render.bytes, second)
    return int(max(render.bytes, shading, held + (_EXPLAIN_IMAGES + _EXPLAIN_FIGURES) * P))


def available_memory() -> tuple[int, str]:
    """(bytes, what limits them): the least of the memory the system has available, the
    address-space and data limits (``ulimit -v`` / ``-d``, minus what the process already
    maps) and the cgroup's (container's) limit minus its usage."""
    import resource

    found = []
    try:
        import psutil

        found.append((psutil.virtual_memory().available, "available memory"))
        info = psutil.Process().memory_info()
        vms, data = info.vms, getattr(info, "data", info.vms)
    except Exception:  # noqa: BLE001 - no psutil, or it cannot read this system: /proc
        meminfo = Path("/proc/meminfo")
        if meminfo.exists():
            for line in meminfo.read_text().splitlines():
                if line.startswith("MemAvailable:"):
                    found.append((int(line.split()[1]) * 1024, "available memory"))
        vms = data = 0
        status = Path("/proc/self/status")
        if status.exists():
            for line in status.read_text().splitlines():
                if line.startswith("VmSize:"):
                    vms = int(line.split()[1]) * 1024
                elif line.startswith("VmData:"):
                    data = int(line.split()[1]) * 1024
    for limit, used, what in ((resource.RLIMIT_AS, vms, "address-space limit (ulimit -v)"),
                              (resource.RLIMIT_DATA, data, "data limit (ulimit -d)")):
        soft = resource.getrlimit(limit)[0]
        if soft != resource.RLIM_INFINITY:
            found.append((soft - used, what))
    for top, now in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                     ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                      "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            cap = Path(top).read_text().strip()
            if cap != "max" and int(cap) < 1 << 60:
                found.append((int(cap) - int(Path(now).read_text()), "container memory limit"))
                break
        except (OSError, ValueError):
            continue
    if not found:
        return 1 << 62, "unknown"
    free, what = min(found)
    return max(0, int(free)), what


def check_memory(estimate: MemoryEstimate) -> None:
    """Refuse a render whose buffers would not fit, before any is allocated: one line."""
    if estimate is None:
        return
    free, what = available_memory()
    if estimate.bytes <= MEMORY_HEADROOM * free:
        return
    raise RenderlabError(
        f"image.width x image.height x render.samples: the render needs about "
        f"{_gb(estimate.bytes)} of memory ({estimate.width}x{estimate.height}, "
        f"{estimate.samples} sample(s): {estimate.per_pixel:.0f} bytes/pixel), more than "
        f"{MEMORY_HEADROOM:.0%} of the {_gb(free)} available to it ({what}); lower "
        f"render.samples or the image size, or free memory")
