"""What a scene needs: which stages run, which are skipped and why.

The plan is decided from the validated scene alone, before any geometry is built, so an
unavailable feature stops the run at once with a one-line error, never silently.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from renderlab.errors import NotAvailableYet, RenderlabError

__all__ = ["Plan", "Step", "make_plan", "AVAILABLE_VISIBILITY", "AVAILABLE_SHADING"]

#: Methods that have landed. A method named in the schema but not here stops with
#: "not available yet" (each arrives with its own issue).
AVAILABLE_VISIBILITY = ("backface_only", "zbuffer", "scanline", "depth_sort", "area_subdivision",
                        "abuffer")
AVAILABLE_SHADING = ("flat", "gouraud", "phong")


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
    shading_methods : tuple of str
        Every shading method some object uses.
    culling : str
        ``render.backface_culling`` as given (auto / on / off); per-object decisions are
        made once geometry exists (auto needs closedness and the eye's position).
    samples : int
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

    def as_dict(self) -> dict:
        return {
            "visibility": self.visibility, "shading": self.shading,
            "shading_methods": list(self.shading_methods), "specular": self.specular,
            "backface_culling": self.culling, "samples": self.samples,
            "formats": list(self.formats), "steps": [s.as_dict() for s in self.steps],
        }


def _check_available(scene) -> None:
    r = scene.render
    if r.visibility not in AVAILABLE_VISIBILITY:
        raise NotAvailableYet(f"render.visibility: {r.visibility}")
    for i, obj in enumerate(scene.objects):
        method = obj.shading or r.shading
        if method not in AVAILABLE_SHADING:
            where = f"objects[{i}].shading" if obj.shading else "render.shading"
            raise NotAvailableYet(f"{where}: {method}")
    for i, light in enumerate(scene.lights):
        if light.type == "area":
            raise NotAvailableYet(f"lights[{i}]: type area (distributed light sources)")
    if r.depth_cue is not None:
        raise NotAvailableYet("render.depth_cue")
    if "tiff_cmyk" in scene.output.formats:
        raise NotAvailableYet("output.formats: tiff_cmyk")
    if scene.output.color_model != "rgb":
        raise NotAvailableYet("output.color_model: cmyk")
    if scene.sweep:
        raise NotAvailableYet("sweep", "render one point with dotted overrides meanwhile")
    if r.visibility != "abuffer":
        used = {o.material for o in scene.objects}
        for name in sorted(used):
            if scene.materials[name].opacity < 1.0:
                raise RenderlabError(
                    f"materials.{name}.opacity: {scene.materials[name].opacity} < 1 needs "
                    f"render.visibility: abuffer (only the A-buffer composites transparent "
                    f"surfaces); set it, or make the material opaque")


def _visibility_note(scene) -> str:
    r = scene.render
    if r.visibility == "depth_sort":
        return "depth_sort: " + ("overlap tests, reordering and splitting" if r.depth_sort.split
                                 else "split: false (the naive painter's: cycles stay wrong)")
    if r.visibility == "abuffer":
        used = {o.material for o in scene.objects}
        transparent = any(scene.materials[m].opacity < 1 for m in used)
        if not transparent and r.samples == 1:
            return ("abuffer: no transparency and samples 1, so it reduces to the depth "
                    "buffer (identical image)")
        return f"abuffer: {r.samples} sample(s) per pixel" + (
            ", transparent surfaces composited in depth order" if transparent else "")
    return r.visibility


def make_plan(scene) -> Plan:
    """Decide the stages of a render of ``scene``.

    Raises
    ------
    NotAvailableYet
        When the scene asks for a method whose issue has not landed.
    """
    _check_available(scene)
    r = scene.render
    methods = tuple(sorted({o.shading or r.shading for o in scene.objects}))
    steps = [Step("geometry", True, f"{len(scene.objects)} object(s)"),
             Step("camera", True, scene.camera.type)]
    if r.visibility == "backface_only":
        steps.append(Step("backface", True, "backface_only: culling is the whole method"))
    elif r.backface_culling == "off":
        steps.append(Step("backface", False, "backface_culling: off"))
    elif r.backface_culling == "on":
        steps.append(Step("backface", True, "backface_culling: on (every object)"))
    else:
        steps.append(Step("backface", True,
                          "auto: closed meshes seen from outside (decided per object)"))
    steps.append(Step("visibility", True, _visibility_note(scene)))
    steps.append(Step("shading", True, ", ".join(methods)))
    kinds = {light.type for light in scene.lights}
    if "ambient" not in kinds:
        steps.append(Step("ambient", False, "no ambient light"))
    if not kinds & {"point", "directional"}:
        steps.append(Step("direct", False, "no point or directional light"))
    used = {o.material for o in scene.objects}
    if all(max(scene.materials[m].ks) == 0 for m in used):
        steps.append(Step("specular", False, "every material has ks = 0"))
    steps.append(Step("depth_cue", False, "render.depth_cue not set"))
    for fmt in ("png", "exr"):
        steps.append(Step(f"write_{fmt}", fmt in scene.output.formats,
                          "requested" if fmt in scene.output.formats else "not in output.formats"))
    return Plan(visibility=r.visibility, shading=r.shading, shading_methods=methods,
                specular=r.specular, culling=r.backface_culling, samples=r.samples,
                formats=tuple(scene.output.formats), steps=steps)
