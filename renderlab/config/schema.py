"""The scene file's schema: pydantic v2 models, one per YAML mapping.

Field names are the contract with users, documented in ``docs/scene-format.md``, which
:mod:`renderlab.config.docs` generates from this module (``make docs``): each model's
docstring introduces its block, and each field's ``#:`` comment (else its ``description``)
is the key's description there, so write them for the person writing a scene. Every model
forbids unknown keys (a typo must not pass silently), rejects NaN and Inf, and is frozen: a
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
    PrivateAttr,
    Tag,
    ValidationError,
    field_validator,
    model_serializer,
    model_validator,
)
from pydantic_core import PydanticCustomError

from renderlab.config.light_objects import (LIGHT_KEYS, light_rectangle, object_corners,
                                            source_problems)
from renderlab.registry import SHADING, VISIBILITY
from renderlab.tolerances import TOL

__all__ = [
    "Scene", "Image", "PerspectiveCamera", "OrthographicCamera", "Material", "Transform",
    "Rotation", "SceneObject", "AmbientLight", "PointLight", "DirectionalLight", "AreaLight",
    "RenderSettings", "DepthCue", "Output", "Reference", "Expect", "SHAPE_TYPES",
    "MAX_IMAGE_SIDE", "PATH_TRACED_KINDS",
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
    """The picture: its size in pixels and the colour behind every object."""

    #: Pixels across; at most ``image.max_side``.
    width: int = Field(gt=0)
    #: Pixels down; at most ``image.max_side``.
    height: int = Field(gt=0)
    #: Linear RGB colour of pixels no object covers; partly covered pixels blend toward it.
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
    #: The eye's position in world space.
    origin: Vec3
    #: The point the camera looks at; must differ from ``origin``.
    target: Vec3
    #: Which way is up in the picture; need not be perpendicular to the view direction,
    #: but must not be parallel to it.
    up: Vec3 = (0.0, 1.0, 0.0)
    #: Near clipping distance along the view direction; nearer surfaces are cut away.
    near: float = Field(0.1, gt=0, allow_inf_nan=False)
    #: Far clipping distance along the view direction; must be greater than ``near``
    #: (perspective: within the far / near ratio the depth test resolves).
    far: float = Field(100.0, gt=0, allow_inf_nan=False)
    #: Frame the objects (true: all of them; a list: the named ones). The target moves to
    #: the centre of their bounding sphere and the origin along the same line to where the
    #: sphere fits the view with a 10 % margin; the field of view is kept (an orthographic
    #: camera gets the ``height`` that fits), and ``near`` / ``far``, when not given, are
    #: set around the sphere.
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
    """A pinhole camera looking from ``origin`` at ``target``: farther objects look smaller.
    ``type`` may be left out (perspective is the default)."""

    type: Literal["perspective"] = "perspective"
    #: The full angle of view in degrees, measured along ``fov_axis``.
    fov: float = Field(40.0, gt=0, lt=180, allow_inf_nan=False, description="degrees")
    #: The image axis ``fov`` spans: ``y`` the height, ``x`` the width; the other follows
    #: from the image's aspect ratio.
    fov_axis: Literal["x", "y"] = "y"


class OrthographicCamera(_CameraBase):
    """A parallel projection: every view ray runs along ``target - origin`` and size does
    not change with distance."""

    type: Literal["orthographic"]
    #: World-space height of the view; the width follows from the image's aspect ratio.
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
    """The coefficients of the illumination model for the objects that name this material.
    There is no ``color`` key: a surface's colour is its ``kd`` (and ``ka``)."""

    #: Ambient reflection coefficient Ka, per channel; unset, it is ``kd``.
    ka: Optional[Color] = Field(None, description="ambient coefficient; defaults to kd")
    #: Diffuse reflection coefficient Kd, per channel: the surface's colour under light.
    kd: Color = (0.5, 0.5, 0.5)
    #: Specular reflection coefficient Ks, per channel: the highlight's colour (0: none).
    ks: Color = (0.0, 0.0, 0.0)
    #: The specular exponent n: larger is a smaller, sharper highlight.
    shininess: float = Field(32.0, ge=0, allow_inf_nan=False)
    #: 1 is opaque; below 1 the surface is see-through, which only the A-buffer
    #: (``render.visibility: abuffer``) renders.
    opacity: float = Field(1.0, ge=0, le=1, allow_inf_nan=False)
    #: Light the surface itself sends to the eye, per channel, added to what it reflects
    #: (a lamp's shade, a screen): the camera sees it, but it lights nothing else unless
    #: an area light takes it (``lights[i].from_object``). In the ``physical`` and
    #: ``direct`` references it is a Mitsuba area emitter, which does light the scene,
    #: from the front of each face only.
    emission: Color = (0.0, 0.0, 0.0)

    @property
    def ambient(self) -> tuple[float, float, float]:
        return self.kd if self.ka is None else self.ka


# --------------------------------------------------------------------------- shapes
class Sphere(_Model):
    """An icosphere: an icosahedron subdivided toward the sphere of radius 1 about the
    origin (20 x 4^subdivisions triangles). There is no ``radius`` key: scale it."""

    type: Literal["sphere"]
    #: How many times each triangle is split in four: 0 is the icosahedron (20 faces),
    #: 3 has 1280 faces, 8 about 1.3 million.
    subdivisions: int = Field(3, ge=0, le=9, description="icosphere subdivision level")


class UVSphere(_Model):
    """A latitude-longitude sphere of radius 1 about the origin, poles on the y axis."""

    type: Literal["uv_sphere"]
    #: Bands of latitude from the +y pole to the -y pole.
    stacks: int = Field(16, ge=2, le=4096)
    #: Segments of longitude around the y axis.
    slices: int = Field(32, ge=3, le=4096)


class Cube(_Model):
    """The cube [-1, 1]^3 (side 2, centred on the origin), six square faces. For a box of
    other proportions, scale it (``transform.scale`` is half the box's sides)."""

    type: Literal["cube"]


class Plane(_Model):
    """A rectangle in the xz-plane through the origin, facing +y, one polygon."""

    type: Literal["plane"]
    #: Its sides along x and z; it spans +-size/2 about the origin.
    size: tuple[Annotated[float, Field(gt=0, allow_inf_nan=False)],
                Annotated[float, Field(gt=0, allow_inf_nan=False)]] = (2.0, 2.0)


class Cylinder(_Model):
    """A cylinder of radius 1 about the y axis, y from -1 to 1."""

    type: Literal["cylinder"]
    #: Sides of the polygon that approximates the circle.
    segments: int = Field(32, ge=3, le=65536)
    #: Close both ends with a flat polygon.
    caps: bool = True


class Cone(_Model):
    """A cone with its apex at (0, 1, 0) and a base circle of radius 1 at y = -1."""

    type: Literal["cone"]
    #: Sides of the polygon that approximates the base circle.
    segments: int = Field(32, ge=3, le=65536)
    #: Close the base with a flat polygon.
    cap: bool = True


class Torus(_Model):
    """A ring: a tube of radius ``minor`` around a circle of radius ``major`` in the
    xz-plane, centred on the origin."""

    type: Literal["torus"]
    #: Radius of the circle the tube follows.
    major: float = Field(1.0, gt=0, allow_inf_nan=False)
    #: Radius of the tube.
    minor: float = Field(0.25, gt=0, allow_inf_nan=False)
    #: Segments around the major circle.
    segments: int = Field(32, ge=3, le=4096, description="around the major circle")
    #: Segments around the tube.
    rings: int = Field(16, ge=3, le=4096, description="around the tube")


class Polygons(_Model):
    """Polygons written out vertex by vertex, as in the course's exercises. Each polygon
    should be planar and convex; it is cut into a fan of triangles from its first vertex."""

    type: Literal["polygons"]
    #: The corner points, numbered from 0 in the order given.
    vertices: list[Vec3] = Field(min_length=3)
    #: One list of vertex numbers per polygon (at least 3 each), counter-clockwise as seen
    #: from the polygon's front.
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
    """A triangle mesh read from a file (OBJ, PLY, STL, glTF or GLB), used as it is
    written: the file's coordinates are object space."""

    type: Literal["mesh"]
    #: The mesh file (OBJ, PLY, STL, glTF, GLB), relative to the scene file's folder.
    path: str = Field(min_length=1, description="OBJ / PLY / STL / glTF, relative to the scene file")


Shape = Annotated[Union[Sphere, UVSphere, Cube, Plane, Cylinder, Cone, Torus, Polygons, MeshFile],
                  Field(discriminator="type")]
SHAPE_TYPES = ("sphere", "uv_sphere", "cube", "plane", "cylinder", "cone", "torus", "polygons",
               "mesh")


class Rotation(_Model):
    """One rotation about an axis through the origin."""

    #: The axis direction (any length but zero).
    axis: Vec3
    #: Degrees, right-handed: counter-clockwise seen from the axis's tip looking back at
    #: the origin.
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
    """Places a shape in the world: scale first, then the rotations in list order, then
    translate. A negative scale mirrors the shape (its faces stay outward)."""

    #: Factors along x, y and z, or one number for all three; none may be zero.
    scale: Annotated[Vec3, BeforeValidator(_scale_to_vec)] = (1.0, 1.0, 1.0)
    #: One rotation, or a list of them applied in order.
    rotate: Annotated[Union[Annotated[Rotation, Tag("mapping")],
                            Annotated[list[Rotation], Tag("list")]],
                      Discriminator(_rotate_kind)] = Field(default_factory=list)
    #: Moves the shape by this vector, last.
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
    """One thing in the scene: a shape, the material it is made of, and where it is."""

    #: A unique name for messages, the run record and ``camera.fit``; unset, the object is
    #: ``object<i>``.
    name: Optional[str] = None
    #: What it is: a mapping whose ``type`` picks one of the shapes below.
    shape: Shape
    #: The name of one of ``materials``.
    material: str = Field(min_length=1)
    #: Give the object smooth vertex normals, averaged over the faces that meet at each
    #: vertex, so that Gouraud and Phong shading hide the facets; false keeps each
    #: polygon's own normal.
    smooth: bool = Field(False, description="vertex normals (Gouraud / Phong) instead of face normals")
    #: This object's shading method, instead of ``render.shading``.
    shading: Optional[Shading] = Field(None, description="overrides render.shading for this object")
    #: How a smooth vertex normal averages its faces' normals: weighted by the corner
    #: angle (independent of how the surface was cut into triangles) or by face area.
    normal_weighting: Literal["angle", "area"] = "angle"
    #: Scale, rotation and translation from the shape's canonical place to the world.
    transform: Transform = Field(default_factory=Transform)


# --------------------------------------------------------------------------- shadows
def _shadow_mode(value):
    # A boolean is what the key held before it was a choice; say which choice fits.
    if value is False:
        return "none"
    if value is True:
        raise ValueError("shadows is a choice, not a switch: give shadow_map (the depth "
                         "buffer seen from each light) or ray (exact shadow rays)")
    return value


#: How shadows are found: ``none`` (the course's local model), ``shadow_map`` (the depth
#: buffer rendered from each light) or ``ray`` (a shadow ray per sample and light).
ShadowMode = Annotated[Literal["none", "shadow_map", "ray"], BeforeValidator(_shadow_mode)]


class ShadowMapSettings(_Model):
    """The shadow maps of ``render.shadows: shadow_map``."""

    #: Texels along each side of a map (each of a point light's six cube faces).
    size: int = Field(1024, ge=16, le=8192)
    #: Percentage-closer filtering: the visible fraction is averaged over pcf x pcf texels
    #: around the lookup (1: one texel, hard edges).
    pcf: int = Field(3, ge=1, le=15)


class AmbientOcclusion(_Model):
    """Ambient occlusion: the ambient term Ia Ka at a point is scaled by the fraction of its
    hemisphere that no surface hides, so creases and contact regions darken and the ambient
    light behaves as a constant sky would."""

    #: Hemisphere rays per sample, cosine-weighted and stratified.
    rays: int = Field(16, ge=1, le=4096)
    #: How far a surface may be and still hide the sky (world units); unset, any distance.
    distance: Optional[float] = Field(None, gt=0, allow_inf_nan=False)


# --------------------------------------------------------------------------- lights
class AmbientLight(_Model):
    """The course's ambient term Ia: light from everywhere, added as Ia Ka to every
    surface. Several ambient lights add up."""

    type: Literal["ambient"]
    #: Ia, per channel.
    intensity: Color


class PointLight(_Model):
    """A point source: light from one position in every direction, weakened with distance
    by the attenuation factor."""

    type: Literal["point"]
    #: Where the light is, in world space.
    position: Vec3
    #: IL, per channel.
    intensity: Color
    #: This light's shadows, instead of ``render.shadows``.
    shadows: Optional[ShadowMode] = Field(None, description="overrides render.shadows for this light")
    #: [a0, a1, a2] of fatt = 1 / (a0 + a1 d + a2 d^2), d the distance to the light: the
    #: default is the inverse square law, [1, 0, 0] no falloff. Not all zero.
    attenuation: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = (0.0, 0.0, 1.0)

    @field_validator("attenuation")
    @classmethod
    def _att(cls, v):
        if sum(v) <= 0:
            raise ValueError("attenuation [a0, a1, a2] must not be all zero "
                             "(fatt = 1 / (a0 + a1 d + a2 d^2) would divide by zero)")
        return v


class DirectionalLight(_Model):
    """The course's parallel source: a light so far away that its rays are parallel and it
    does not fall off with distance."""

    type: Literal["directional"]
    #: The direction the light travels (from the light toward the scene), any length but
    #: zero.
    direction: Vec3 = Field(description="the direction the light travels")
    #: IL, per channel.
    intensity: Color
    #: This light's shadows, instead of ``render.shadows``.
    shadows: Optional[ShadowMode] = Field(None, description="overrides render.shadows for this light")

    @field_validator("direction")
    @classmethod
    def _dir(cls, v):
        return _nonzero(v, "light direction")


class AreaLight(_Model):
    """The course's distributed source: a rectangle that emits from one side. Its diffuse
    light is Lambert's closed form for the rectangle (``sampling: exact``) or the sum of
    ``samples`` point sub-lights (``sampling: grid``); its specular light always comes from
    the sub-lights. It has ``radiance``, not ``intensity``. The rectangle and radiance are
    either given (``center``, ``u``, ``v``, ``radiance``) or taken from a glowing object
    (``from_object``), never both."""

    type: Literal["area"]
    #: The rectangle's centre.
    center: Optional[Vec3] = None
    #: One edge vector: the rectangle spans center +- u/2 +- v/2.
    u: Optional[Vec3] = None
    #: The other edge vector; u x v (not zero) is the side the light shines to.
    v: Optional[Vec3] = None
    #: L, per channel: each of the N sub-lights is a point light of intensity
    #: L (A / N) cos(theta_light), A = |u x v| the area.
    radiance: Optional[Color] = None
    #: The name of an object that is this light: its shape one planar parallelogram (a
    #: ``plane``, or ``polygons`` with one 4-vertex face), its material's ``emission`` over
    #: pi the radiance (the course's light units are pi times smaller than radiance, so the
    #: lamp lights the scene as a surface the camera sees with that emission does). The
    #: light is that face after the object's transform, shining to the side its normal
    #: (its winding) points to, and the object never shadows its own light. Replaces
    #: ``center``, ``u``, ``v`` and ``radiance``, which must then be left out.
    from_object: Optional[str] = Field(None, min_length=1, description=(
        "an emissive parallelogram object whose face and emission are the light"))
    samples: int = Field(16, ge=1, le=65536, description=(
        "N, the number of point sub-lights: an nu x nv grid with nu * nv = N whose cells are "
        "closest to square (sqrt(N) x sqrt(N) for a square light and a square N). With "
        "`sampling: exact` they carry only the specular term, so N still matters where a "
        "lit material has ks != 0, and with shadows: the shadow rays (or maps) go to the "
        "sub-lights, so N sets how finely a penumbra steps"))
    #: How the diffuse term is computed. ``exact``: Lambert's formula for the irradiance
    #: from a polygon, E = L N.Phi with Phi = 1/2 sum theta_i unit(r_i x r_(i+1)) over the
    #: rectangle's edges seen from the point (clipped to the part above the point's
    #: tangent plane): no discretization error. ``grid``: the midpoint rule over the
    #: ``samples`` sub-lights, error O(1/N). The specular term uses the sub-lights either
    #: way (it has no closed form).
    sampling: Literal["exact", "grid"] = "exact"
    #: This light's shadows, instead of ``render.shadows``; an area light is shadowed per
    #: sub-light, so its shadows have penumbrae.
    shadows: Optional[ShadowMode] = Field(None, description="overrides render.shadows for this light")

    @model_validator(mode="wrap")
    @classmethod
    def _rectangle_or_object(cls, data, handler):
        # the rectangle's keys are required exactly when no object supplies them: missing
        # ones are reported as any missing key, beside the light's other problems
        if not isinstance(data, dict):
            return handler(data)
        own = [k for k in LIGHT_KEYS if data.get(k) is not None]
        if data.get("from_object") is not None:
            if own:
                raise ValueError(
                    f"{own[0]}: from_object {data['from_object']!r} gives the light its "
                    f"rectangle and radiance; remove {', '.join(own)} or from_object")
            return handler(data)
        errors = [{"type": "missing", "loc": (k,), "input": data}
                  for k in LIGHT_KEYS if data.get(k) is None]
        light = None
        try:
            light = handler(data)
        except ValidationError as exc:
            errors += _init_errors(exc)
        if errors:
            raise ValidationError.from_exception_data(cls.__name__, errors)
        return light

    @model_validator(mode="after")
    def _area(self):
        u, v = self.u, self.v
        if u is None or v is None:  # from an object: checked with the object
            return self
        n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
        if math.sqrt(sum(c * c for c in n)) < TOL.zero_vector:
            which = "u" if math.sqrt(sum(c * c for c in u)) < TOL.zero_vector else "v"
            raise ValueError(
                f"{which}: the area light has zero area: u {list(u)} and v {list(v)} are "
                f"parallel or zero (|u x v| = 0); give two edges that span a rectangle")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # a light from an object is written as the file has it (the object supplies the
        # rest again when the dump is read back)
        out = handler(self)
        if self.from_object is not None and isinstance(out, dict):
            for k in LIGHT_KEYS:
                out.pop(k, None)
        return out


Light = Annotated[Union[AmbientLight, PointLight, DirectionalLight, AreaLight],
                  Field(discriminator="type")]


# --------------------------------------------------------------------------- render / output
class DepthCue(_Model):
    """Depth cueing: a surface at view depth d keeps the fraction f(d) of its colour and
    takes the rest from the background, ``f c + (1 - f) background``; f is ``max`` up to
    ``near``, ``min`` from ``far`` on, linear between."""

    #: View depth (distance along the view direction) where the fade starts.
    near: float = Field(allow_inf_nan=False)
    #: View depth where it ends; greater than ``near``.
    far: float = Field(allow_inf_nan=False)
    #: The factor f at and beyond ``far``.
    min: float = Field(0.25, ge=0, allow_inf_nan=False)
    #: The factor f at and before ``near``.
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
    """How the picture is made: the visible-surface and shading methods and their settings.
    Besides the keys below, ``render.<method>`` holds the options of a registered method
    that has some (``render.depth_sort.split``), checked by that method's own model and
    defaulted when absent."""

    model_config = ConfigDict(extra="allow")

    #: The visible-surface method (see the visibility methods).
    visibility: Visibility = "zbuffer"
    #: Remove faces turned away from the eye before visibility: ``on`` for every object,
    #: ``off`` for none, ``auto`` for closed, opaque meshes seen from outside (culling an
    #: open or see-through one would remove surfaces that show).
    backface_culling: Literal["auto", "on", "off"] = "auto"
    #: The shading method of every object that does not name its own (see the shading
    #: methods).
    shading: Shading = "phong"
    #: The specular term: ``phong`` is max(R.V, 0)^n, ``blinn`` max(N.H, 0)^n.
    specular: Literal["phong", "blinn"] = "phong"
    #: Samples per pixel, averaged (anti-aliasing; the A-buffer's coverage masks).
    samples: int = Field(1, ge=1, le=64)
    #: Where the samples lie in the pixel, the same in every pixel and for every
    #: visibility method: ``grid``, a regular grid (one sample at the centre of each cell);
    #: ``stratified``, one point per cell jittered from a fixed seed (reproducible);
    #: ``halton``, the first ``samples`` points of the (2, 3) Halton sequence.
    sample_pattern: Literal["grid", "stratified", "halton"] = "grid"
    #: How much of a pixel a surface covers: ``samples``, the fraction of its samples;
    #: ``exact`` (``visibility: abuffer`` only), the area of each triangle clipped to the
    #: pixel square, the samples deciding only which surface hides which.
    coverage: Literal["samples", "exact"] = "samples"
    #: Fade distant surfaces toward the background (see depth cue); unset, none.
    depth_cue: Optional[DepthCue] = None
    #: Shadows of every light that does not name its own: ``none``, the course's local
    #: model, where nothing casts shadows; ``ray``, a shadow ray from every visible sample
    #: to every light through the scene's BVH (exact; an area light per sub-light, so
    #: penumbrae come out); ``shadow_map``, the depth buffer rendered from each light and
    #: looked up per sample (see ``shadow_map``).
    shadows: ShadowMode = "none"
    #: The maps of ``shadows: shadow_map``.
    shadow_map: ShadowMapSettings = Field(default_factory=ShadowMapSettings)
    #: Occlude the ambient term by hemisphere rays through the scene's BVH (see ambient
    #: occlusion); unset, the course's constant ambient term.
    ambient_occlusion: Optional[AmbientOcclusion] = None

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

    @model_validator(mode="after")
    def _shadows_need_depth(self):
        if self.ambient_occlusion is not None and self.visibility == "backface_only":
            raise ValueError("ambient_occlusion needs a visible-surface method; "
                             "backface_only only removes back faces: pick another "
                             "render.visibility or leave ambient_occlusion unset")
        if self.shadows != "none" and self.visibility == "backface_only":
            raise ValueError(f"shadows: {self.shadows} needs a visible-surface method; "
                             f"backface_only only removes back faces, so which surface a "
                             f"sample sees (and what shadows it) is undecided: pick "
                             f"another render.visibility or shadows: none")
        return self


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
    """The files a render writes, beside ``run.json``."""

    #: ``png`` is 8-bit sRGB, ``exr`` linear float RGB with a depth channel, ``tiff_cmyk``
    #: an 8-bit CMYK TIFF plus one PNG per ink (needs ``color_model: cmyk``).
    formats: list[Literal["png", "exr", "tiff_cmyk"]] = Field(default_factory=lambda: ["png", "exr"],
                                                            min_length=1)
    #: ``cmyk`` goes with the ``tiff_cmyk`` format (each needs the other).
    color_model: Literal["rgb", "cmyk"] = "rgb"


class Reference(_Model):
    """The Mitsuba 3 ground truth a render is measured against (``renderlab reference``,
    ``compare``, ``report``); it does not change the render itself."""

    #: ``textbook``: the course's illumination model on the same triangles, ray cast;
    #: ``analytic``: the same on Mitsuba's exact shapes where a shape has one; ``physical``:
    #: Mitsuba's path tracer, with shadows and indirect light; ``direct``: the same path
    #: tracer stopped at depth 2, i.e. direct light with shadows plus the emissive surfaces
    #: the camera sees (no indirect light; opaque materials only).
    kind: Literal["textbook", "analytic", "physical", "direct"] = "textbook"
    #: Samples per pixel of the reference render.
    spp: int = Field(256, ge=1, le=1 << 16)
    #: Mitsuba's variant: ``auto`` takes the fast ``llvm_ad_rgb`` where it works here,
    #: else ``scalar_rgb``.
    variant: Literal["auto", "llvm_ad_rgb", "scalar_rgb"] = "auto"
    #: The longest light path the ``physical`` kind's path tracer follows; ``textbook`` and
    #: ``analytic`` ignore it, and ``kind: direct`` (always depth 2) refuses it.
    max_depth: int = Field(8, ge=1, le=64, description="path depth for kind: physical")

    @model_validator(mode="after")
    def _depth_of_direct(self):
        # set explicitly, a depth with kind direct is a misunderstanding: it would be ignored
        if self.kind == "direct" and "max_depth" in self.model_fields_set:
            raise ValueError(f"max_depth: kind direct always traces depth 2 (direct light "
                             f"only), so max_depth {self.max_depth} would be ignored; remove "
                             f"reference.max_depth or use kind physical")
        return self


#: The reference kinds Mitsuba's ``path`` integrator renders with its own emitters.
PATH_TRACED_KINDS = ("physical", "direct")


class Expect(_Model):
    """Accuracy gates against the reference, checked by ``renderlab report --check``
    (``make check``); each one left unset is not checked."""

    #: Upper bound on the RMSE of the linear image against the reference.
    max_rmse: Optional[float] = Field(None, ge=0, allow_inf_nan=False)
    #: Upper bound on the fraction of pixels whose visible object differs from the
    #: reference's.
    max_visibility_mismatch: Optional[float] = Field(None, ge=0, le=1, allow_inf_nan=False)
    #: Upper bound on the median per-pixel absolute error (metrics.json's image).
    p50_abs_error: Optional[float] = Field(None, ge=0, allow_inf_nan=False)
    #: Upper bound on the 95th percentile of the per-pixel absolute error.
    p95_abs_error: Optional[float] = Field(None, ge=0, allow_inf_nan=False)
    #: Upper bound on the 99th percentile of the per-pixel absolute error.
    p99_abs_error: Optional[float] = Field(None, ge=0, allow_inf_nan=False)


# --------------------------------------------------------------------------- scene
class Scene(_Model):
    """A whole scene file."""

    #: The scene's name, and its output folder's (``out/<name>/``); unset, the file's stem.
    name: Optional[str] = None
    #: The picture's size and background.
    image: Image
    #: Where the eye is and how it projects (``type`` perspective or orthographic).
    camera: Camera
    #: Named materials (at least one), each a mapping of the model's coefficients.
    materials: dict[str, Material] = Field(min_length=1)
    #: The objects (at least one).
    objects: list[SceneObject] = Field(min_length=1)
    #: The lights, each a mapping whose ``type`` picks the kind; with none, every object
    #: is black.
    lights: list[Light] = Field(default_factory=list)
    #: The methods and their settings.
    render: RenderSettings = Field(default_factory=RenderSettings)
    #: The files written.
    output: Output = Field(default_factory=Output)
    #: The ground truth renders are measured against.
    reference: Reference = Field(default_factory=Reference)
    #: Accuracy gates; unset, none.
    expect: Optional[Expect] = None
    #: Makes the file a sweep: dotted paths, each with a list of values; every
    #: combination is one render (``renderlab sweep``).
    sweep: Optional[dict[str, list]] = None

    #: The file this was loaded from (absolute), set by the loader; None if built in Python.
    #: Not a scene-file key, and left out of dumps: run.json and the reference cache's hash
    #: describe the scene, not where it was read.
    source: Optional[Path] = Field(None, exclude=True, repr=False)
    #: A mesh file's default scene: why it is smooth or flat and which way is up (set by
    #: the loader; run.json's ``stats.mesh_scene``). Not a field: no scene file holds it.
    _mesh_scene: Optional[dict] = PrivateAttr(None)

    @property
    def mesh_scene(self) -> Optional[dict]:
        """The default scene's choices when loaded from a mesh file, else None."""
        return self._mesh_scene

    @property
    def base_dir(self) -> Path:
        """The folder relative paths (meshes) resolve against: the file's, else the cwd."""
        return self.source.parent if self.source is not None else Path.cwd()

    @field_validator("lights")
    @classmethod
    def _lights_from_objects(cls, lights, info):
        # an area light from an object becomes an ordinary one here, so that every later
        # stage sees its rectangle; one that cannot is left for _references to report
        objects, materials = info.data.get("objects"), info.data.get("materials")
        if objects is None or materials is None:
            return lights
        out = []
        for i, light in enumerate(lights):
            name = getattr(light, "from_object", None)
            if name is not None and not source_problems(f"lights[{i}]", name, objects,
                                                        materials):
                obj = next(o for o in objects if o.name == name)
                light = light.model_copy(update=light_rectangle(
                    object_corners(obj), materials[obj.material].emission))
            out.append(light)
        return out

    @model_validator(mode="after")
    def _references(self):
        bad = _reference_problems(self.materials, [(o.material, o.name) for o in self.objects])
        for i, light in enumerate(self.lights):
            if getattr(light, "from_object", None) is not None:
                bad += source_problems(f"lights[{i}]", light.from_object, self.objects,
                                       self.materials)
        if isinstance(self.camera.fit, tuple):
            names = [o.name for o in self.objects if o.name]
            for name in self.camera.fit:
                if name not in names:
                    close = difflib.get_close_matches(name, names, n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    bad.append(f"camera.fit: unknown object {name!r}{hint}; named objects "
                               f"are: {', '.join(names) or 'none (give objects a name)'}")
        if self.render.visibility == "backface_only":
            for i, light in enumerate(self.lights):
                mode = getattr(light, "shadows", None)
                if mode not in (None, "none"):
                    bad.append(f"lights[{i}].shadows: {mode} needs a visible-surface method; "
                               f"render.visibility backface_only only removes back faces: "
                               f"pick another render.visibility or shadows: none")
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
