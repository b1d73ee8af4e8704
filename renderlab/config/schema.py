"""The scene file's schema: pydantic v2 models, one per YAML mapping.

Field names are the contract of ``shared/design/scene-format.md``. Every model forbids
unknown keys (a typo must not pass silently), rejects NaN and Inf, and is frozen: a
validated :class:`Scene` is never mutated by later stages.

A model validator's ``ValueError`` may hold several lines, one problem each, each led by
the field path it concerns relative to the model (``"width: ..."``,
``"objects[1].material: ..."``); the loader reports each at that field's file position.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PlainValidator,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from renderlab.registry import SHADING, VISIBILITY
from renderlab.tolerances import TOL

__all__ = [
    "Scene", "Image", "PerspectiveCamera", "OrthographicCamera", "Material", "Transform",
    "Rotation", "SceneObject", "AmbientLight", "PointLight", "DirectionalLight", "AreaLight",
    "RenderSettings", "DepthCue", "Output", "Reference", "Expect", "SHAPE_TYPES",
    "MAX_IMAGE_SIDE",
]

#: Largest image side accepted unless ``image.max_side`` raises it: a typo such as
#: ``width: 10240000`` would otherwise try to allocate tens of GiB.
MAX_IMAGE_SIDE = 8192


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True,
                              validate_default=True)


def _grey_to_rgb(value):
    """A scalar colour means grey: ``0.6`` is ``[0.6, 0.6, 0.6]``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return (value, value, value)
    return value


FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
Color = Annotated[tuple[NonNegFloat, NonNegFloat, NonNegFloat], BeforeValidator(_grey_to_rgb)]
UnitColor = Annotated[
    tuple[Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)],
          Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)],
          Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]],
    BeforeValidator(_grey_to_rgb),
]


def _sci(x: float) -> str:
    """A limit for messages: 1e+09 -> ``1e9``, 1e-12 -> ``1e-12``."""
    mantissa, exp = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exp)}"


def _nonzero(v: tuple[float, float, float], what: str) -> tuple[float, float, float]:
    if math.sqrt(sum(c * c for c in v)) < TOL.zero_vector:
        raise ValueError(f"{what} must be a non-zero vector")
    return v


def _method_name(registry):
    """A validator accepting the names in a stage's registry (planned ones included), with
    pydantic's own ``literal_error`` so a wrong name reads like any other wrong choice."""
    def check(value):
        names = registry.names(planned=True)
        if isinstance(value, str) and value in names:
            return value
        quoted = [f"{n!r}" for n in names] or ["a registered method"]
        expected = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + f" or {quoted[-1]}"
        raise PydanticCustomError("literal_error", "Input should be {expected}",
                                  {"expected": expected})
    return PlainValidator(check, json_schema_input_type=str)


Visibility = Annotated[str, _method_name(VISIBILITY)]
Shading = Annotated[str, _method_name(SHADING)]


# --------------------------------------------------------------------------- image
class Image(_Model):
    width: int = Field(gt=0)
    height: int = Field(gt=0)
    background: Color = (0.0, 0.0, 0.0)
    max_side: int = Field(MAX_IMAGE_SIDE, gt=0,
                          description="safety cap on width and height; raise it on purpose")

    @model_validator(mode="after")
    def _cap(self):
        bad = [f"{side}: expected at most {self.max_side} pixels (the image.max_side cap), "
               f"found {getattr(self, side)}; set image.max_side to allow it"
               for side in ("width", "height") if getattr(self, side) > self.max_side]
        if bad:
            raise ValueError("\n".join(bad))
        return self


# --------------------------------------------------------------------------- camera
def _fit_value(value):
    """``camera.fit``: true / false, or a non-empty list of object names."""
    if isinstance(value, bool):
        return value
    if isinstance(value, (list, tuple)) and value and \
            all(isinstance(v, str) and v for v in value):
        return tuple(value)
    raise PydanticCustomError("fit_type", "Input should be true, false or a non-empty list "
                              "of object names")


class _CameraBase(_Model):
    origin: Vec3
    target: Vec3
    up: Vec3 = (0.0, 1.0, 0.0)
    near: float = Field(0.1, gt=0, allow_inf_nan=False)
    far: float = Field(100.0, gt=0, allow_inf_nan=False)
    fit: Annotated[Union[bool, tuple[str, ...]], PlainValidator(
        _fit_value, json_schema_input_type=Union[bool, list[str]])] = Field(False, description=(
            "frame the objects' bounding sphere (all, or the listed names) once geometry "
            "exists: target its centre, origin along the same direction at the distance "
            "that fits it, fov kept (orthographic: height set); near / far widened when "
            "not given"))

    @model_validator(mode="after")
    def _check(self):
        bad = []
        d = [t - o for t, o in zip(self.target, self.origin)]
        u = self.up
        dn, un = math.sqrt(sum(c * c for c in d)), math.sqrt(sum(c * c for c in u))
        if dn < TOL.zero_vector:
            bad.append("target: camera target equals its origin: there is no view direction")
        if un < TOL.zero_vector:
            bad.append("up: camera up must be a non-zero vector")
        if dn >= TOL.zero_vector and un >= TOL.zero_vector:
            cross = (d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2],
                     d[0] * u[1] - d[1] * u[0])
            if math.sqrt(sum(c * c for c in cross)) <= TOL.parallel_up * dn * un:
                bad.append(f"up: camera up {list(u)} is parallel to the view direction "
                           f"(target - origin = {d}); choose an up vector that is not")
        if self.far <= self.near:
            bad.append(f"far: camera far ({self.far}) must be greater than near ({self.near})")
        elif getattr(self, "type", None) == "perspective" and \
                self.far > TOL.max_far_near * self.near:
            bad.append(f"near: far / near = {self.far / self.near:.3g} is more than "
                       f"{_sci(TOL.max_far_near)}, beyond what the depth test resolves "
                       f"(~1.1e-16 * far / near "
                       f"relative at the far plane, past float32's 1.2e-7): raise near to at "
                       f"least {self.far / TOL.max_far_near:.3g} or lower far")
        if bad:
            raise ValueError("\n".join(bad))
        return self


class PerspectiveCamera(_CameraBase):
    type: Literal["perspective"] = "perspective"
    fov: float = Field(40.0, gt=0, lt=180, allow_inf_nan=False, description="degrees")
    fov_axis: Literal["x", "y"] = "y"


class OrthographicCamera(_CameraBase):
    type: Literal["orthographic"]
    height: float = Field(gt=0, allow_inf_nan=False,
                          description="world-space height of the view")


def _camera_kind(value):
    """``camera.type`` selects the model and defaults to perspective (its model's default)."""
    if isinstance(value, dict):
        kind = value.get("type", "perspective")
    else:
        kind = getattr(value, "type", None)
    return kind if isinstance(kind, str) else repr(kind)


Camera = Annotated[Union[Annotated[PerspectiveCamera, Tag("perspective")],
                         Annotated[OrthographicCamera, Tag("orthographic")]],
                   Discriminator(_camera_kind)]


# --------------------------------------------------------------------------- materials
class Material(_Model):
    ka: Optional[Color] = Field(None, description="ambient coefficient; defaults to kd")
    kd: Color = (0.5, 0.5, 0.5)
    ks: Color = (0.0, 0.0, 0.0)
    shininess: float = Field(32.0, ge=0, allow_inf_nan=False)
    opacity: float = Field(1.0, ge=0, le=1, allow_inf_nan=False)

    @property
    def ambient(self) -> tuple[float, float, float]:
        return self.kd if self.ka is None else self.ka


# --------------------------------------------------------------------------- shapes
class Sphere(_Model):
    type: Literal["sphere"]
    subdivisions: int = Field(3, ge=0, le=9, description="icosphere subdivision level")


class UVSphere(_Model):
    type: Literal["uv_sphere"]
    stacks: int = Field(16, ge=2, le=4096)
    slices: int = Field(32, ge=3, le=4096)


class Cube(_Model):
    type: Literal["cube"]


class Plane(_Model):
    type: Literal["plane"]
    size: tuple[Annotated[float, Field(gt=0, allow_inf_nan=False)],
                Annotated[float, Field(gt=0, allow_inf_nan=False)]] = (2.0, 2.0)


class Cylinder(_Model):
    type: Literal["cylinder"]
    segments: int = Field(32, ge=3, le=65536)
    caps: bool = True


class Cone(_Model):
    type: Literal["cone"]
    segments: int = Field(32, ge=3, le=65536)
    cap: bool = True


class Torus(_Model):
    type: Literal["torus"]
    major: float = Field(1.0, gt=0, allow_inf_nan=False)
    minor: float = Field(0.25, gt=0, allow_inf_nan=False)
    segments: int = Field(32, ge=3, le=4096, description="around the major circle")
    rings: int = Field(16, ge=3, le=4096, description="around the tube")


class Polygons(_Model):
    type: Literal["polygons"]
    vertices: list[Vec3] = Field(min_length=3)
    faces: list[list[Annotated[int, Field(ge=0)]]] = Field(min_length=1)

    @model_validator(mode="after")
    def _indices(self):
        n, bad = len(self.vertices), []
        for i, face in enumerate(self.faces):
            if len(face) < 3:
                bad.append(f"faces[{i}]: has {len(face)} vertices; a polygon needs at least 3")
            out = [k for k in face if k >= n]
            if out:
                bad.append(f"faces[{i}]: refers to vertex {out[0]}, but there are only "
                           f"{n} vertices (indices 0..{n - 1})")
        if len(bad) > 5:
            bad = bad[:5] + [f"faces: {len(bad) - 5} more faces with bad indices"]
        if bad:
            raise ValueError("\n".join(bad))
        return self


class MeshFile(_Model):
    type: Literal["mesh"]
    path: str = Field(min_length=1, description="OBJ / PLY / STL / glTF, relative to the scene file")


Shape = Annotated[Union[Sphere, UVSphere, Cube, Plane, Cylinder, Cone, Torus, Polygons, MeshFile],
                  Field(discriminator="type")]
SHAPE_TYPES = ("sphere", "uv_sphere", "cube", "plane", "cylinder", "cone", "torus", "polygons",
               "mesh")


class Rotation(_Model):
    axis: Vec3
    angle: FiniteFloat = Field(description="degrees, counter-clockwise about axis")

    @field_validator("axis")
    @classmethod
    def _axis(cls, v):
        return _nonzero(v, "rotation axis")


def _scale_to_vec(value):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return (value, value, value)
    return value


NonZeroFloat = Annotated[float, Field(allow_inf_nan=False)]


def _rotate_kind(value) -> str:
    """``rotate`` is one rotation (a mapping) or a list: validate as whichever it is, so
    that an error reports that form's problems only."""
    return "list" if isinstance(value, (list, tuple)) else "mapping"


class Transform(_Model):
    """Applied scale, then rotate (in list order), then translate."""

    scale: Annotated[Vec3, BeforeValidator(_scale_to_vec)] = (1.0, 1.0, 1.0)
    rotate: Annotated[Union[Annotated[Rotation, Tag("mapping")],
                            Annotated[list[Rotation], Tag("list")]],
                      Discriminator(_rotate_kind)] = Field(default_factory=list)
    translate: Vec3 = (0.0, 0.0, 0.0)

    @field_validator("scale")
    @classmethod
    def _scale(cls, v):
        if any(c == 0 for c in v):
            raise ValueError("scale components must be non-zero (a zero scale flattens the object)")
        if any(abs(c) < TOL.zero_scale for c in v):
            raise ValueError(f"scale components must be at least {_sci(TOL.zero_scale)} in "
                             f"magnitude (a smaller scale is zero to the renderer: the normal "
                             f"transform divides by it)")
        return v

    @property
    def rotations(self) -> list[Rotation]:
        return [self.rotate] if isinstance(self.rotate, Rotation) else list(self.rotate)


class SceneObject(_Model):
    name: Optional[str] = None
    shape: Shape
    material: str = Field(min_length=1)
    smooth: bool = Field(False, description="vertex normals (Gouraud / Phong) instead of face normals")
    shading: Optional[Shading] = Field(None, description="overrides render.shading for this object")
    normal_weighting: Literal["angle", "area"] = "angle"
    transform: Transform = Field(default_factory=Transform)


# --------------------------------------------------------------------------- lights
class AmbientLight(_Model):
    type: Literal["ambient"]
    intensity: Color


class PointLight(_Model):
    type: Literal["point"]
    position: Vec3
    intensity: Color
    attenuation: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = (0.0, 0.0, 1.0)

    @field_validator("attenuation")
    @classmethod
    def _att(cls, v):
        if sum(v) <= 0:
            raise ValueError("attenuation [a0, a1, a2] must not be all zero "
                             "(fatt = 1 / (a0 + a1 d + a2 d^2) would divide by zero)")
        return v


class DirectionalLight(_Model):
    type: Literal["directional"]
    direction: Vec3 = Field(description="the direction the light travels")
    intensity: Color

    @field_validator("direction")
    @classmethod
    def _dir(cls, v):
        return _nonzero(v, "light direction")


class AreaLight(_Model):
    type: Literal["area"]
    center: Vec3
    u: Vec3
    v: Vec3
    radiance: Color
    samples: int = Field(16, ge=1, le=65536, description=(
        "N, the number of point sub-lights: an nu x nv grid with nu * nv = N whose cells are "
        "closest to square (sqrt(N) x sqrt(N) for a square light and a square N)"))

    @model_validator(mode="after")
    def _area(self):
        u, v = self.u, self.v
        n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
        if math.sqrt(sum(c * c for c in n)) < TOL.zero_vector:
            which = "u" if math.sqrt(sum(c * c for c in u)) < TOL.zero_vector else "v"
            raise ValueError(
                f"{which}: the area light has zero area: u {list(u)} and v {list(v)} are "
                f"parallel or zero (|u x v| = 0); give two edges that span a rectangle")
        return self


Light = Annotated[Union[AmbientLight, PointLight, DirectionalLight, AreaLight],
                  Field(discriminator="type")]


# --------------------------------------------------------------------------- render / output
class DepthCue(_Model):
    near: float = Field(allow_inf_nan=False)
    far: float = Field(allow_inf_nan=False)
    min: float = Field(0.25, ge=0, allow_inf_nan=False)
    max: float = Field(1.0, ge=0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _range(self):
        if self.far <= self.near:
            raise ValueError(f"far: depth_cue far ({self.far}) must be greater than near "
                             f"({self.near})")
        return self


def _method_options_models() -> dict:
    """{name: options model} of every registered method that has one (all stages)."""
    models = dict(VISIBILITY.options_models())
    models.update(SHADING.options_models())
    return models


class RenderSettings(_Model):
    """``render:``; besides the fields below, ``render.<method>`` holds the options of a
    registered method that has an options model (``render.depth_sort.split``), validated
    by that model and defaulted when absent."""

    model_config = ConfigDict(extra="allow")

    visibility: Visibility = "zbuffer"
    backface_culling: Literal["auto", "on", "off"] = "auto"
    shading: Shading = "phong"
    specular: Literal["phong", "blinn"] = "phong"
    samples: int = Field(1, ge=1, le=64)
    depth_cue: Optional[DepthCue] = None
    shadows: bool = False

    @classmethod
    def extra_fields(cls) -> dict:
        """The option blocks the registries add: {name: options model} (schema walkers)."""
        return _method_options_models()

    @model_validator(mode="wrap")
    @classmethod
    def _method_options(cls, data, handler):
        # Options blocks are validated by their methods' own models, and every problem,
        # theirs and the fixed fields', is reported at once with its full location.
        if not isinstance(data, dict):
            return handler(data)
        models = _method_options_models()
        fixed = {k: v for k, v in data.items() if k in cls.model_fields}
        errors = [{"type": "extra_forbidden", "loc": (k,), "input": v}
                  for k, v in data.items() if k not in cls.model_fields and k not in models]
        settings = None
        try:
            settings = handler(fixed)
        except ValidationError as exc:
            errors += _init_errors(exc)
        options = {}
        for name, model in models.items():
            try:
                options[name] = model.model_validate(data.get(name, {}))
            except ValidationError as exc:
                errors += _init_errors(exc, (name,))
        if errors:
            raise ValidationError.from_exception_data(cls.__name__, errors)
        settings.__pydantic_extra__.update(options)
        return settings

    @field_validator("samples")
    @classmethod
    def _samples(cls, v):
        from renderlab.raster.samples import SUPPORTED_SAMPLES
        if v not in SUPPORTED_SAMPLES:
            raise ValueError(f"samples must be one of {list(SUPPORTED_SAMPLES)}")
        return v

    @field_validator("shadows")
    @classmethod
    def _shadows(cls, v):
        if v:
            raise ValueError("the course's local illumination model has no shadows; "
                             "use reference.kind: physical to see them")
        return v


def _init_errors(exc: ValidationError, prefix: tuple = ()) -> list:
    """``exc``'s errors as ``from_exception_data`` input, their locations under ``prefix``."""
    out = []
    for e in exc.errors(include_url=False):
        kind = e["type"]
        if kind in ("value_error", "assertion_error"):
            kind = PydanticCustomError(kind, "{error}", {"error": str(e["ctx"]["error"])})
        err = {"type": kind, "loc": prefix + tuple(e["loc"]), "input": e["input"]}
        if "ctx" in e and not isinstance(kind, PydanticCustomError):
            err["ctx"] = e["ctx"]
        out.append(err)
    return out


class Output(_Model):
    formats: list[Literal["png", "exr", "tiff_cmyk"]] = Field(default_factory=lambda: ["png", "exr"],
                                                            min_length=1)
    color_model: Literal["rgb", "cmyk"] = "rgb"


class Reference(_Model):
    kind: Literal["textbook", "analytic", "physical"] = "textbook"
    spp: int = Field(256, ge=1, le=1 << 16)
    variant: Literal["auto", "llvm_ad_rgb", "scalar_rgb"] = "auto"
    max_depth: int = Field(8, ge=1, le=64, description="path depth for kind: physical")


class Expect(_Model):
    max_rmse: Optional[float] = Field(None, ge=0, allow_inf_nan=False)
    max_visibility_mismatch: Optional[float] = Field(None, ge=0, le=1, allow_inf_nan=False)
    #: Upper bounds on percentiles of the per-pixel absolute error (metrics.json's image).
    p50_abs_error: Optional[float] = Field(None, ge=0, allow_inf_nan=False)
    p95_abs_error: Optional[float] = Field(None, ge=0, allow_inf_nan=False)
    p99_abs_error: Optional[float] = Field(None, ge=0, allow_inf_nan=False)


# --------------------------------------------------------------------------- scene
class Scene(_Model):
    name: Optional[str] = None
    image: Image
    camera: Camera
    materials: dict[str, Material] = Field(min_length=1)
    objects: list[SceneObject] = Field(min_length=1)
    lights: list[Light] = Field(default_factory=list)
    render: RenderSettings = Field(default_factory=RenderSettings)
    output: Output = Field(default_factory=Output)
    reference: Reference = Field(default_factory=Reference)
    expect: Optional[Expect] = None
    sweep: Optional[dict[str, list]] = None

    #: The file this was loaded from (absolute), set by the loader; None if built in Python.
    #: Not a scene-file key, and left out of dumps: run.json and the reference cache's hash
    #: describe the scene, not where it was read.
    source: Optional[Path] = Field(None, exclude=True, repr=False)

    @property
    def base_dir(self) -> Path:
        """The folder relative paths (meshes) resolve against: the file's, else the cwd."""
        return self.source.parent if self.source is not None else Path.cwd()

    @model_validator(mode="after")
    def _references(self):
        bad = _reference_problems(self.materials, [(o.material, o.name) for o in self.objects])
        if isinstance(self.camera.fit, tuple):
            names = [o.name for o in self.objects if o.name]
            for name in self.camera.fit:
                if name not in names:
                    close = difflib.get_close_matches(name, names, n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    bad.append(f"camera.fit: unknown object {name!r}{hint}; named objects "
                               f"are: {', '.join(names) or 'none (give objects a name)'}")
        if bad:
            raise ValueError("\n".join(bad))
        return self


def _reference_problems(materials, objects) -> list[str]:
    """Unknown materials and repeated object names, one ``objects[i].field: ...`` line each.

    Parameters
    ----------
    materials : container of str
        The defined material names.
    objects : sequence of (material, name)
        Per object; entries that are not strings are skipped (their type is reported elsewhere).
    """
    bad, first = [], {}
    known = sorted(str(m) for m in materials)
    for i, (material, name) in enumerate(objects):
        if isinstance(material, str) and material and material not in materials:
            close = difflib.get_close_matches(material, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            defined = f"defined materials are: {', '.join(known)}" if known else \
                "no materials are defined"
            bad.append(f"objects[{i}].material: unknown material {material!r}{hint}; {defined}")
        if isinstance(name, str) and name:
            if name in first:
                bad.append(f"objects[{i}].name: object name {name!r} is already used by "
                           f"objects[{first[name]}]; names must be unique")
            first.setdefault(name, i)
    return bad
