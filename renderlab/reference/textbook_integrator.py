"""The course's local illumination model as a Mitsuba integrator, with shadow rays where
the scene asks for shadows.

At the first hit of each camera ray::

    I = Ia Ka + sum_lights fatt IL (Kd max(N.L, 0) + Ks spec),
    spec = max(R.V, 0)^n (phong) or max(N.H, 0)^n (blinn); 0 where N.L <= 0

with N the shading normal (interpolated vertex normals or the face normal), negated where
the viewer sees the back of the geometric surface (two-sided lighting decided per face, as
renderlab's Gouraud / Phong shading do: a smooth normal tilting away from the eye near a
silhouette is not flipped on its own), spec = 1 where N.L > 0 for shininess 0, and
V from the point to the eye (``-ray.d``: the constant view direction for orthographic
cameras). Lights the scene shadows (``render.shadows`` or a light's own, either mode)
count only where a shadow ray from the hit reaches them (Mitsuba's ``ray_test``, or where
some surface is see-through the product of ``1 - opacity`` over the surfaces the ray
crosses; an area light's ray goes to its own sample point, and passes through the object
the light is, ``from_object``); the others are unshadowed,
the course's local model. There are no Mitsuba emitters: the integrator evaluates the
lights itself from plain tables (and, with ambient occlusion, hides the ambient term
where a cosine-weighted ray meets a surface), so every attenuation
``fatt = 1 / (a0 + a1 d + a2 d^2)`` is exact and no pi conversion is involved. Area lights are integrated by Monte Carlo over
the rectangle (``L A cos_light / d^2`` per sample), i.e. the limit of the course's
sub-light grid. Surfaces with opacity a < 1 composite ``a F + (1 - a) B`` over the surfaces
behind them (up to ``MAX_LAYERS``). Misses add 0; the ``coverage`` AOV (1 - the remaining
transmittance) box-filters to the pixel's alpha, for compositing the background.

Materials are per object: the hit shape's id (``o<object>_<part>``, ``convert.py``) maps to
the object index, through the shape registry id in JIT variants and the shape's ``id()``
in scalar ones (``docs/design.md``, "The ground truth: Mitsuba 3").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["TextbookSetup", "make_integrator", "object_index_of_id", "MAX_LAYERS"]

#: Transparent surfaces composited along one ray at most (each one is a ray cast).
MAX_LAYERS = 8


@dataclass(frozen=True)
class TextbookSetup:
    """Plain-data inputs of the textbook integrator, in the course's units.

    Attributes
    ----------
    ambient : (3,) float
        Ia.
    ka, kd, ks : (nobj, 3) float
        Per-object material coefficients.
    shininess : (nobj,) float
    opacity : (nobj,) float
        Where < 1 the ray goes on: layers composite as ``a F + (1 - a) B`` (A-buffer).
    specular : {"phong", "blinn"}
    point_position, point_intensity, point_attenuation, point_normal : (np, 3) float
        As :class:`renderlab.scene.lights.LightTable` (a zero normal is isotropic).
    dir_direction, dir_intensity : (nd, 3) float
        Unit direction the light travels; IL.
    area_center, area_u, area_v, area_radiance : (na, 3) float
        Rectangles centre +- u/2 +- v/2 emitting radiance L toward u x v.
    point_shadowed, dir_shadowed, area_shadowed : (np,), (nd,), (na,) bool
        The lights a shadow ray is cast to (the scene's ``shadows``, whichever mode):
        each one's term counts only where the ray reaches it. Empty: none.
    area_source : (na,) int
        The object each area light is (``from_object``), whose surfaces its shadow rays
        pass through: its sample points lie on them. -1 (or empty): none.
    occlusion_distance : float or None
        With ``render.ambient_occlusion``: the ambient term counts only where a
        cosine-weighted ray about the (eye-side) geometric normal meets nothing this near
        (inf: nothing at all); one ray per sample, so the spp average is the occlusion.
        None: the course's constant ambient term.
    emission : (nobj, 3) float or None
        Per object, what its surface sends to the eye itself (added at the hit).
    """

    ambient: np.ndarray
    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray
    opacity: np.ndarray | None = None
    specular: str = "phong"
    point_position: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    point_intensity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    point_attenuation: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    point_normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    dir_direction: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    dir_intensity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    area_center: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    area_u: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    area_v: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    area_radiance: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    point_shadowed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    dir_shadowed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    area_shadowed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    area_source: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    occlusion_distance: float | None = None
    emission: np.ndarray | None = None

    @property
    def layers(self) -> int:
        """Surfaces composited per ray: 1 when every object is opaque."""
        if self.opacity is None or np.all(np.asarray(self.opacity) >= 1.0):
            return 1
        return MAX_LAYERS

    @property
    def monte_carlo_lights(self) -> bool:
        """True when the integrand is random beyond the pixel footprint (area lights)."""
        return len(self.area_center) > 0


def object_index_of_id(shape_id: str) -> int:
    """Object index from a converted shape id ``o<index>_<part>``; -1 for other shapes."""
    if shape_id.startswith("o"):
        head = shape_id[1:].split("_", 1)[0]
        if head.isdigit():
            return int(head)
    return -1


def _make_class(mi, dr):
    jit = mi.variant().startswith(("llvm", "cuda"))

    def _v(a):
        return mi.Vector3f(*[float(c) for c in a])

    def _c(a):
        return mi.Color3f(*[float(c) for c in a])

    class TextbookIntegrator(mi.SamplingIntegrator):
        def __init__(self, props):
            mi.SamplingIntegrator.__init__(self, props)
            self.setup = None

        def configure(self, scene, setup: TextbookSetup):
            """Attach the light and material tables and map ``scene``'s shapes to objects."""
            self.setup = setup
            nobj = len(setup.kd)
            self._opacity = (np.ones(nobj) if setup.opacity is None
                             else np.asarray(setup.opacity, float))
            shapes = list(scene.shapes())
            objs = [object_index_of_id(s.id()) for s in shapes]
            if jit:
                rids = [int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s))[0]) for s in shapes]
                table = np.zeros(max(rids, default=0) + 1, np.uint32)
                for r, o in zip(rids, objs):
                    table[r] = max(o, 0)
                self._table = mi.UInt32(table)
                self._ka = mi.Float(np.ravel(setup.ka).astype(np.float32))
                self._kd = mi.Float(np.ravel(setup.kd).astype(np.float32))
                self._ks = mi.Float(np.ravel(setup.ks).astype(np.float32))
                self._n = mi.Float(np.ravel(setup.shininess).astype(np.float32))
                self._a = mi.Float(self._opacity.astype(np.float32))
                if setup.emission is not None:
                    self._e = mi.Float(np.ravel(setup.emission).astype(np.float32))
            else:
                self._by_id = {s.id(): max(o, 0) for s, o in zip(shapes, objs)}
            return self

        def _emitted(self, si, valid):
            """The hit object's own emission."""
            if jit:
                rid = dr.reinterpret_array(mi.UInt32, si.shape)
                obj = dr.gather(mi.UInt32, self._table, rid, valid)
                return dr.gather(mi.Color3f, self._e, obj, valid)
            return _c(self.setup.emission[self._by_id[si.shape.id()]])

        def _object(self, si, valid):
            """The hit's object index (0 where there is no hit)."""
            if jit:
                rid = dr.reinterpret_array(mi.UInt32, si.shape)
                return dr.gather(mi.UInt32, self._table, rid, valid)
            return self._by_id[si.shape.id()] if bool(valid) else 0

        def _material(self, si, valid):
            st = self.setup
            if jit:
                rid = dr.reinterpret_array(mi.UInt32, si.shape)
                obj = dr.gather(mi.UInt32, self._table, rid, valid)
                return (dr.gather(mi.Color3f, self._ka, obj, valid),
                        dr.gather(mi.Color3f, self._kd, obj, valid),
                        dr.gather(mi.Color3f, self._ks, obj, valid),
                        dr.gather(mi.Float, self._n, obj, valid),
                        dr.gather(mi.Float, self._a, obj, valid))
            o = self._by_id[si.shape.id()]
            return (_c(st.ka[o]), _c(st.kd[o]), _c(st.ks[o]), mi.Float(float(st.shininess[o])),
                    mi.Float(float(self._opacity[o])))

        def _shade(self, n, l, v, kd, ks, shin):
            ndl = dr.dot(n, l)
            lit = ndl > 0
            if self.setup.specular == "phong":
                x = dr.dot(2.0 * ndl * n - l, v)
            else:
                x = dr.dot(n, dr.normalize(l + v))
            # max(x, 0)^n with 0^0 = 1 (shininess 0: spec = 1 wherever N.L > 0)
            spec = dr.select(lit & ((x > 0) | (shin == 0)),
                             dr.power(dr.maximum(x, 1e-30), shin), mi.Float(0.0))
            return kd * dr.maximum(ndl, 0.0) + ks * spec

        def _reaches(self, scene, si, target, valid, directional=False, source=-1):
            """What of a shadow ray from the hit reaches ``target`` (a point, or for a
            parallel source the direction towards it); the surfaces of object ``source``
            (>= 0, the lamp the target lies on) let it through."""
            ray = si.spawn_ray(target) if directional else si.spawn_ray_to(target)
            return self._through(scene, ray, valid, source)

        def _through(self, scene, ray, valid, source=-1):
            """The fraction of ``ray`` no surface stops before its end: 0 or 1 where every
            object is opaque, else the product of ``1 - opacity`` over the surfaces it
            crosses (up to ``MAX_LAYERS`` of them), as renderlab's shadow rays let a
            see-through face pass part of the light. The surfaces of object ``source``
            (>= 0) are stepped over: a planar lamp is crossed at most twice, at a shared
            edge."""
            if self.setup.layers == 1 and source < 0:
                return dr.select(scene.ray_test(ray, valid), mi.Float(0.0), mi.Float(1.0))
            through = mi.Float(1.0)
            alive = mi.Bool(valid)
            ray = mi.Ray3f(ray)
            for _ in range(MAX_LAYERS + (2 if source >= 0 else 0)):
                hit_si = scene.ray_intersect(ray, alive)
                hit = alive & hit_si.is_valid()
                if not jit and not hit:
                    break
                stops = hit if source < 0 else hit & (self._object(hit_si, hit) != source)
                a = self._material(hit_si, hit)[4]
                through = dr.select(stops, through * (1.0 - a), through)
                alive = hit & (through > 0.0)
                if not jit and not alive:
                    break
                rest = ray.maxt - hit_si.t
                ray = hit_si.spawn_ray(ray.d)
                ray.maxt = dr.maximum(rest, 0.0)
            return through

        def _illuminate(self, si, ray, sampler, valid, mat, scene=None):
            """I at one hit: ambient + every light, shadowed where the setup says."""
            st = self.setup
            shadowed_p = list(st.point_shadowed) or [False] * len(st.point_position)
            shadowed_d = list(st.dir_shadowed) or [False] * len(st.dir_direction)
            shadowed_a = list(st.area_shadowed) or [False] * len(st.area_center)
            sources = list(st.area_source) or [-1] * len(st.area_center)
            ka, kd, ks, shin = mat[:4]
            v = -mi.Vector3f(ray.d)
            n = mi.Vector3f(si.sh_frame.n)
            n = dr.select(dr.squared_norm(n) > 0.5, n, mi.Vector3f(si.n))
            # two-sided, decided per face: where the viewer sees the back of the geometric
            # surface, negate the shading normal (as renderlab's shading does)
            n = dr.select(dr.dot(mi.Vector3f(si.n), v) < 0, -n, n)
            p = mi.Point3f(si.p)
            result = _c(st.ambient) * ka
            if st.occlusion_distance is not None:
                ng = mi.Vector3f(si.n)
                ng = dr.select(dr.dot(ng, v) < 0, -ng, ng)
                local = mi.warp.square_to_cosine_hemisphere(sampler.next_2d(valid))
                ray_ao = si.spawn_ray(mi.Frame3f(ng).to_world(local))
                if np.isfinite(st.occlusion_distance):
                    ray_ao.maxt = float(st.occlusion_distance)
                result = result * self._through(scene, ray_ao, valid)
            for pos, il, att, nl, sh in zip(st.point_position, st.point_intensity,
                                            st.point_attenuation, st.point_normal, shadowed_p):
                lv = _v(pos) - p
                d2 = dr.squared_norm(lv)
                d = dr.sqrt(d2)
                l = lv / dr.maximum(d, 1e-30)
                # fatt = 1 / (a0 + a1 d + a2 d^2); a light exactly at P adds nothing
                fatt = dr.select(d2 > 0, 1.0 / (float(att[0]) + float(att[1]) * d
                                                + float(att[2]) * d2), mi.Float(0.0))
                if np.any(nl != 0):
                    fatt = fatt * dr.maximum(dr.dot(dr.normalize(_v(nl)), -l), 0.0)
                if sh:
                    fatt = fatt * self._reaches(scene, si, mi.Point3f(_v(pos)), valid)
                result += _c(il) * fatt * self._shade(n, l, v, kd, ks, shin)
            for dirn, il, sh in zip(st.dir_direction, st.dir_intensity, shadowed_d):
                term = _c(il) * self._shade(n, -_v(dirn), v, kd, ks, shin)
                if sh:
                    term = term * self._reaches(scene, si, -_v(dirn), valid, True)
                result += term
            for c, u, w, rad, sh, src in zip(st.area_center, st.area_u, st.area_v,
                                             st.area_radiance, shadowed_a, sources):
                normal = np.cross(u, w)
                area = float(np.linalg.norm(normal))
                s2 = sampler.next_2d(valid)
                x = _v(c) + (s2.x - 0.5) * _v(u) + (s2.y - 0.5) * _v(w)
                lv = x - p
                d2 = dr.squared_norm(lv)
                l = lv / dr.sqrt(d2)
                cos_l = dr.maximum(dr.dot(_v(normal / area), -l), 0.0)
                if sh:
                    cos_l = cos_l * self._reaches(scene, si, mi.Point3f(x), valid,
                                                  source=int(src))
                result += _c(rad) * (area * cos_l / d2) * self._shade(n, l, v, kd, ks, shin)
            return result

        def sample(self, scene, sampler, ray, medium=None, active=True):
            result = mi.Color3f(0.0)
            trans = mi.Float(1.0)
            alive = active
            first = None
            ray = mi.Ray3f(ray)
            for _ in range(self.setup.layers):
                si = scene.ray_intersect(ray, alive)
                hit = alive & si.is_valid()
                first = hit if first is None else first
                if not jit and not hit:
                    break
                mat = self._material(si, hit)
                a = mat[4]
                shade = self._illuminate(si, ray, sampler, hit, mat, scene)
                if self.setup.emission is not None:
                    shade = shade + self._emitted(si, hit)
                result += dr.select(hit, trans * a * shade, mi.Color3f(0.0))
                trans = dr.select(hit, trans * (1.0 - a), trans)
                alive = hit & (a < 1.0)
                if not jit and not alive:
                    break
                ray = si.spawn_ray(ray.d)
            coverage = 1.0 - trans  # box-filtered: the pixel's alpha
            return result, first, [mi.Float(coverage)]

        def aov_names(self):
            return ["coverage"]

        def to_string(self):
            return "TextbookIntegrator[]"

    return TextbookIntegrator


_CLASSES: dict = {}


def make_integrator(scene, setup: TextbookSetup):
    """A configured textbook integrator for a loaded ``mi.Scene`` (current variant)."""
    import drjit as dr
    import mitsuba as mi

    variant = mi.variant()
    if variant not in _CLASSES:
        _CLASSES[variant] = _make_class(mi, dr)
    integrator = _CLASSES[variant](mi.Properties())
    return integrator.configure(scene, setup)
