"""Shadows in the shading stage: each light's visible fraction taken out of the shaded image.

For a pixel of S samples, the shading method gives ``C = (1/S) sum_s c_s`` with every
light; the shadowed pixel is ::

    C - (1/S) sum_s sum_g (1 - v_g(s)) c_g(s)

where ``g`` runs over the shadowed lights (an area light is one, all its sub-lights
together; with ambient occlusion the ambient term is one more), ``v_g(s)`` is the fraction
of light ``g`` that reaches sample ``s`` (:mod:`.rays` or :mod:`.shadow_map`), and
``c_g(s)`` is the colour the same shading method gives the sample with light ``g`` alone
(a direct light: no ambient; the ambient group: the ambient term alone). ``c_g`` is
shaded only for the samples with ``v_g < 1``, one sample position at a time (a buffer of
one sample per pixel, at that position), so the method's own interpolation and lighting
decide it. Where every light
reaches a sample the correction is exactly zero: the pixel is bit for bit the unshadowed
one.

A sample's point is its face's vertices weighted by its barycentrics, the shading
methods' own point. Its face normal is turned to the side the eye sees (the shading
methods' two-sided rule); a ray starts off the face along it, on the side of the light.
The sources are weighed with the sample's shading normal turned the same way: the
interpolated vertex normal where the object's shading method interpolates them (Gouraud,
Phong, fast Phong on a smooth object), else the face normal.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ShadowGroup", "Shadows", "prepare_shadows", "sample_frames", "object_kinds"]


@dataclass(frozen=True)
class ShadowGroup:
    """One shadowed light.

    Attributes
    ----------
    label : str
        ``lights[i]``, its place in the scene file.
    kind : str
        The light's type.
    mode : {"ray", "shadow_map", "ambient_occlusion"}
    lights : LightTable
        The light alone (an area light: its sub-lights), no ambient; for the ambient
        group (``mode`` ``"ambient_occlusion"``) the ambient term alone.
    source : int
        The object that is this light (an area light's ``from_object``), whose faces
        never stand between a point and the light; -1 for none.
    """

    label: str
    kind: str
    mode: str
    lights: object
    source: int = -1


@dataclass
class Shadows:
    """What one render needs to shadow its lights; built by :func:`prepare_shadows`.

    Attributes
    ----------
    groups : list of ShadowGroup
    geometry : Geometry
    opacity : (nf,) float64
        Each face's material opacity (a face lets ``1 - opacity`` through).
    map_settings : ShadowMapSettings
    object_kind : (nobj,) int8
        2 for a planar object, 1 for a closed convex one, 0 for any other
        (:func:`object_kinds`): what a ray from the object's own points may skip.
    occlusion : AmbientOcclusion or None
        ``render.ambient_occlusion``: the ambient term is then a group of its own.
    interpolated : (nobj,) bool
        The objects whose shading method interpolates vertex normals (their samples'
        sources are weighed with those; the others' with the face normal).
    stats : dict
        Filled while shading: per light, samples tested, rays cast, samples shadowed.
    seconds : float
        Time spent finding visible fractions (not shading).
    """

    groups: list
    geometry: object
    opacity: np.ndarray
    map_settings: object
    object_kind: np.ndarray = None
    occlusion: object = None
    interpolated: np.ndarray = None
    stats: dict = field(default_factory=dict)
    seconds: float = 0.0
    _bvh: object = None
    _boxes: tuple = None
    _maps: object = None

    # ------------------------------------------------------------------ the fractions
    @property
    def offset(self) -> float:
        """How far a shadow ray starts off its face (world units)."""
        from renderlab.tolerances import TOL

        v = np.asarray(self.geometry.vertices)
        if not len(v):
            return 0.0
        # the scene's size sets the rounding of the barycentric points; a scene far from
        # the origin adds float64's own rounding of its coordinates, far smaller
        size = float(np.linalg.norm(np.ptp(v, axis=0)))
        return TOL.shadow_offset * size + 64 * np.finfo(np.float64).eps * float(np.abs(v).max())

    def visibility(self, group: ShadowGroup, frames) -> tuple[np.ndarray, int]:
        """(n,) float64 visible fraction of ``group`` at the points of ``frames``
        (:func:`sample_frames`), and the rays cast (0 for shadow maps)."""
        pts, nrm, snrm, own, own_obj, safe = frames
        if group.mode == "ray":
            return self._rays(group, pts, nrm, snrm, own, own_obj, safe)
        if group.mode == "ambient_occlusion":
            return self._occlusion(pts, nrm, own, own_obj, safe)
        return self._from_maps(group, pts, nrm, snrm), 0

    def _object_boxes(self):
        """(nobj, 3) float64 lower and upper corners of each object's faces' box, grown
        as the BVH's boxes are."""
        from renderlab.visibility.ray_casting.bvh import PAD

        g = self.geometry
        nobj = len(g.object_names)
        lo = np.full((nobj, 3), np.inf)
        hi = np.full((nobj, 3), -np.inf)
        corners = np.asarray(g.vertices, np.float64)[np.asarray(g.faces, np.int64)]
        obj = np.asarray(g.face_object, np.int64)
        np.minimum.at(lo, obj, corners.min(axis=1))
        np.maximum.at(hi, obj, corners.max(axis=1))
        v = np.asarray(g.vertices, np.float64)
        pad = PAD * max(float(np.abs(v).max() + np.ptp(v, axis=0).max()), 1e-300)
        return np.ascontiguousarray(lo - pad), np.ascontiguousarray(hi + pad)

    def _tree(self):
        """The scene's BVH and the objects' boxes, built (or found) once per render."""
        from renderlab.scene.derived import derived
        from renderlab.visibility.ray_casting.bvh import scene_bvh

        if self._bvh is None:
            self._bvh = scene_bvh(self.geometry)
            # the boxes depend on which object each face is in, too
            split = hashlib.blake2b(np.ascontiguousarray(self.geometry.face_object, np.int32),
                                    digest_size=12).hexdigest()
            self._boxes = derived(self.geometry, f"object_boxes {split}",
                                  lambda g: self._object_boxes())
            self.stats["bvh"] = {"nodes": self._bvh.n_nodes, "depth": self._bvh.depth,
                                 "seconds": round(self._bvh.seconds, 6)}
        return self._bvh, self._boxes

    def _scene_arrays(self, source: int = -1) -> tuple:
        """What every ray kernel reads of the scene, in their argument order: vertices,
        faces, each face's ``1 - opacity``, face objects, the objects' boxes, the BVH and
        its walk stack's size. The faces of object ``source`` (>= 0) let all light
        through: a lamp's own face, which its sub-lights lie on, must not stop them."""
        b, boxes = self._tree()
        g = self.geometry
        passes = np.ascontiguousarray(1.0 - self.opacity, np.float64)
        if source >= 0:
            passes = passes.copy()
            passes[np.asarray(g.face_object) == source] = 1.0
        return (np.ascontiguousarray(g.vertices, np.float64),
                np.ascontiguousarray(g.faces, np.int32), passes,
                np.ascontiguousarray(g.face_object, np.int32), *boxes,
                b.lo, b.hi, b.left, b.right, b.start, b.count, b.order, b.depth + 2)

    def _occlusion(self, pts, nrm, own, own_obj, safe):
        from renderlab.shadows.rays import ambient_visibility

        ao = self.occlusion
        out = np.empty(len(pts))
        rays = ambient_visibility(pts, nrm, own, own_obj, safe, int(ao.rays),
                                  np.inf if ao.distance is None else float(ao.distance),
                                  *self._scene_arrays(), self.offset, out)
        return out, int(rays)

    def _rays(self, group, pts, nrm, snrm, own, own_obj, safe):
        from renderlab.shading.illumination import pack_lights
        from renderlab.shadows.rays import group_visibility

        _, points, dirs, _ = pack_lights(group.lights)
        out = np.empty(len(pts))
        rays = group_visibility(pts, nrm, snrm, own, own_obj, safe, points, dirs,
                                *self._scene_arrays(group.source), self.offset, out)
        return out, int(rays)

    def _from_maps(self, group, pts, nrm, snrm):
        from renderlab.shadows.shadow_map import ShadowMaps

        if self._maps is None:
            self._maps = ShadowMaps(self.geometry, self.map_settings.size,
                                    self.map_settings.pcf)
        lights = group.lights
        total = np.zeros(len(pts))
        lit = np.zeros(len(pts))
        for k in range(lights.n_point):
            w = _point_weight(lights, k, pts, snrm)
            on = w > 0
            if on.any():
                v = np.ones(len(pts))
                v[on] = self._maps.point(lights.point_position[k], pts[on], nrm[on],
                                         skip=group.source)
                total += w
                lit += w * v
        for k in range(lights.n_directional):
            d = np.asarray(lights.dir_direction[k], np.float64)
            w = np.maximum(snrm @ -d, 0.0) * float(np.sum(lights.dir_intensity[k]))
            on = w > 0
            if on.any():
                v = np.ones(len(pts))
                v[on] = self._maps.directional(d, pts[on], nrm[on])
                total += w
                lit += w * v
        out = np.ones(len(pts))
        has = total > 0
        out[has] = lit[has] / total[has]
        self.stats["shadow_maps"] = dict(self._maps.stats)
        return out

    # ------------------------------------------------------------------ the correction
    def wrap(self, shade_buffer):
        """``shade_buffer`` (the shading stage's per-buffer function) with this render's
        shadows taken out of what it returns."""
        def shade_shadowed(frags, geometry, camera, materials, lights, specular, *, stats):
            rgb = shade_buffer(frags, geometry, camera, materials, lights, specular,
                               stats=stats)
            return self._take_out(rgb, frags, geometry, camera, materials, specular,
                                  shade_buffer)
        return shade_shadowed

    def _take_out(self, rgb, frags, geometry, camera, materials, specular, shade_buffer):
        from renderlab.raster.fragments import FragmentBuffer

        h, w, ns = frags.prim.shape
        flat = np.flatnonzero(frags.prim.reshape(-1) >= 0)
        if not len(flat):
            return rgb
        t0 = time.perf_counter()
        frames = sample_frames(frags, geometry, camera, flat, self.object_kind,
                               self.interpolated)
        self.seconds += time.perf_counter() - t0
        taken = np.zeros((h * w, 3))
        touched = np.zeros(h * w, np.bool_)
        for group in self.groups:
            t0 = time.perf_counter()
            vis, rays = self.visibility(group, frames)
            self.seconds += time.perf_counter() - t0
            need = vis < 1.0
            st = self.stats.setdefault(group.label, {"type": group.kind, "mode": group.mode,
                                                     "samples_tested": 0, "rays": 0,
                                                     "samples_shadowed": 0,
                                                     "samples_in_umbra": 0})
            st["samples_tested"] += int(len(flat))
            st["rays"] += rays
            st["samples_shadowed"] += int(need.sum())
            st["samples_in_umbra"] += int((vis <= 0.0).sum())
            if not need.any():
                continue
            idx = flat[need]
            dim = 1.0 - vis[need]
            pixel, which = np.divmod(idx, ns)
            for s in np.unique(which):
                mine = which == s
                prim = np.full(h * w, -1, np.int32)
                prim[pixel[mine]] = frags.prim.reshape(-1)[idx[mine]]
                one = FragmentBuffer(prim=prim.reshape(h, w, 1),
                                     depth=np.ascontiguousarray(frags.depth[:, :, s:s + 1]),
                                     bary=np.ascontiguousarray(frags.bary[:, :, s:s + 1]),
                                     offsets=frags.offsets[s:s + 1])
                alone = shade_buffer(one, geometry, camera, materials, group.lights,
                                     specular, stats={})
                at = pixel[mine]  # one sample position: each pixel at most once
                taken[at] += dim[mine, None] * alone.reshape(-1, 3)[at]
                touched[at] = True
        if not touched.any():
            return rgb
        out = rgb.reshape(-1, 3).copy()
        # rounding may leave -1 ulp where a light was the whole of the colour
        out[touched] = np.maximum(out[touched] - taken[touched] / ns, 0.0)
        return out.reshape(h, w, 3)


def _point_weight(lights, k, pts, nrm):
    """(n,) float64: what point source ``k`` adds to the diffuse term at the points
    (intensity x attenuation x emitter cosine x N.L), the ray kernel's weight."""
    to = lights.point_position[k] - pts
    d = np.linalg.norm(to, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        l = to / d[:, None]
        a0, a1, a2 = lights.point_attenuation[k]
        w = np.einsum("ij,ij->i", nrm, l) / (a0 + a1 * d + a2 * d * d)
        e = lights.point_normal[k]
        if e @ e > 0:
            w = w * np.maximum(-(l @ e), 0.0)
    w = np.where((d > 0) & (w > 0), w, 0.0)
    return w * float(np.sum(lights.point_intensity[k]))


def sample_frames(frags, geometry, camera, flat, object_kind=None, interpolated=None):
    """The world point, the eye-side face normal, the face and object of given samples.

    Parameters
    ----------
    frags : FragmentBuffer
    geometry : Geometry
    camera : CameraModel
    flat : (n,) int
        Covered samples, as indices into ``frags.prim.reshape(-1)``.
    object_kind : (nobj,) int8, optional
        :func:`object_kinds`; None: every object may shadow itself.
    interpolated : (nobj,) bool, optional
        Objects whose shading normal is the interpolated vertex normal; None: every
        object's whose vertex normals are set.

    Returns
    -------
    pts : (n, 3) float64
        The face's corners weighted by the sample's barycentrics.
    nrm : (n, 3) float64
        Unit face normals, negated where the eye is behind the face's plane.
    snrm : (n, 3) float64
        Unit interpolated vertex normals, turned with the face (the face normal where
        they vanish).
    own : (n,) int32
    own_obj : (n,) int32
    safe : (n,) bool
        The sample's own object cannot shadow it.
    """
    from renderlab.shading.illumination import pack_camera
    from renderlab.shadows.rays import sample_frames_kernel

    n = len(flat)
    perspective, eye, forward = pack_camera(camera)
    nobj = len(geometry.object_names)
    kind = (np.zeros(nobj, np.int8) if object_kind is None
            else np.ascontiguousarray(object_kind, np.int8))
    smooth = (np.ones(nobj, np.bool_) if interpolated is None
              else np.ascontiguousarray(interpolated, np.bool_))
    out = (np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int32),
           np.empty(n, np.int32), np.empty(n, np.bool_))
    sample_frames_kernel(np.ascontiguousarray(frags.prim, np.int32).reshape(-1),
                         np.ascontiguousarray(frags.bary, np.float32).reshape(-1, 2),
                         np.ascontiguousarray(flat, np.int64),
                         np.ascontiguousarray(geometry.vertices, np.float64),
                         np.ascontiguousarray(geometry.normals, np.float64),
                         np.ascontiguousarray(geometry.faces, np.int32),
                         np.ascontiguousarray(geometry.face_normals, np.float64),
                         np.ascontiguousarray(geometry.face_object, np.int32), kind, smooth,
                         perspective, eye, forward, *out)
    return out


# --------------------------------------------------------------------------- the plan
_CONVEX = {"sphere", "uv_sphere", "cube", "plane"}


def _convex(obj) -> bool:
    """The object's surface is convex (so never shadows itself where a light faces it)."""
    shape = obj.shape
    if shape.type in _CONVEX:
        return True
    if shape.type == "cylinder":
        return bool(shape.caps)
    if shape.type == "cone":
        return bool(shape.cap)
    return False


def _object_index(scene, name) -> int:
    """The index of the object called ``name`` in ``scene.objects``; -1 for None."""
    if name is None:
        return -1
    return next(i for i, o in enumerate(scene.objects) if o.name == name)


def object_kinds(scene, geometry) -> np.ndarray:
    """(nobj,) int8: 2 for a plane, which shadows nothing of itself; 1 for a closed convex
    shape, whose outside it does not shadow (a segment between two points of a convex
    body's surface stays inside the body); 0 for every other object, which may."""
    kinds = np.zeros(len(scene.objects), np.int8)
    for i, obj in enumerate(scene.objects):
        if obj.shape.type == "plane":
            kinds[i] = 2
        elif _convex(obj) and bool(geometry.object_closed[i]):
            kinds[i] = 1
    return kinds


def check_map_memory(scene) -> None:
    """Refuse, before any buffer is allocated, shadow maps that would not fit: a render
    keeps every map it draws (up to six float32 cube faces per point source, an area
    light's sub-lights each one), counted from the scene file alone."""
    from renderlab.errors import RenderlabError
    from renderlab.plan import MEMORY_HEADROOM, _gb, available_memory

    size = scene.render.shadow_map.size
    maps = []
    for i, light in enumerate(scene.lights):
        if light.type == "ambient" or (light.shadows or scene.render.shadows) != "shadow_map":
            continue
        sources = light.samples if light.type == "area" else 1
        maps.append((f"lights[{i}]", light.type, sources,
                     sources if light.type == "directional" else 6 * sources))
    need = sum(m[3] for m in maps) * size * size * 4
    if not need:
        return
    free, what = available_memory()
    if need <= MEMORY_HEADROOM * free:
        return
    label, kind, sources, _ = max(maps, key=lambda m: m[3])
    raise RenderlabError(
        f"render.shadow_map.size: {sum(m[3] for m in maps)} shadow maps of {size}x{size} "
        f"need about {_gb(need)}, more than {MEMORY_HEADROOM:.0%} of the {_gb(free)} "
        f"available ({what}); {label} ({kind}, {sources} source(s)) needs the most: give "
        f"it shadows: ray, fewer samples, or a smaller render.shadow_map.size")


def prepare_shadows(scene, geometry, materials, kept, dropped=(),
                    object_shading=None) -> tuple[Shadows | None, bool, str]:
    """The render's shadowed lights, or None, and the plan's words for the shadow step.

    Parameters
    ----------
    scene : Scene
    geometry : Geometry
    materials : MaterialTable
    kept : sequence of bool
        Per ``scene.lights``: the light may light a visible face
        (:func:`renderlab.culling.reachable_lights`).
    dropped : sequence of (index, type, why)
        Why each light that is not kept was dropped (``reachable_lights``' reasons).
    object_shading : sequence of str, optional
        Each object's shading method (``Plan.object_shading``): where it interpolates
        vertex normals, they weigh the sources; default ``render.shading`` for all.

    Returns
    -------
    shadows : Shadows or None
        None where no light is shadowed.
    ran : bool
    why : str
    """
    from renderlab.scene.lights import light_table

    asked, skipped, groups = [], [], []
    for i, (light, keep) in enumerate(zip(scene.lights, kept)):
        if light.type == "ambient":
            continue
        mode = light.shadows if light.shadows is not None else scene.render.shadows
        if mode == "none":
            continue
        label = f"lights[{i}]"
        asked.append(label)
        if not keep:
            why = next((w for k, _, w in dropped if k == i), "it lights no visible face")
            skipped.append(f"{label}: {why}")
            continue
        source = getattr(light, "from_object", None)
        groups.append(ShadowGroup(label, light.type, mode, light_table([light]),
                                  _object_index(scene, source)))
    ao = scene.render.ambient_occlusion
    ambient = sum((np.asarray(light.intensity, np.float64) for light in scene.lights
                   if light.type == "ambient"), np.zeros(3))
    if not asked and ao is None:
        return None, False, "none: the course's local model casts no shadows"
    lone_plane = len(scene.objects) == 1 and scene.objects[0].shape.type == "plane"
    if groups and lone_plane:
        skipped += [f"{g.label}: the scene's one object ({geometry.object_names[0]}) is a "
                    f"plane, which shadows no part of itself" for g in groups]
        groups = []
    words = [f"{g.label} ({g.kind}): {'shadow rays' if g.mode == 'ray' else 'shadow maps'}"
             for g in groups]
    if ao is not None:
        reach = "any distance" if ao.distance is None else f"{ao.distance:g}"
        if not ambient.any():
            skipped.append("ambient occlusion: the scene has no ambient light")
        elif lone_plane:
            skipped.append("ambient occlusion: the scene's one object is a plane, which "
                           "hides none of its own sky")
        else:
            table = light_table([light for light in scene.lights if light.type == "ambient"])
            groups.append(ShadowGroup("ambient", "ambient", "ambient_occlusion", table))
            words.append(f"ambient: occluded by {ao.rays} hemisphere ray(s) a sample, "
                         f"within {reach}")
    if skipped:
        words.append("skipped " + "; ".join(skipped))
    if not groups:
        return None, False, "; ".join(words)
    face_opacity = np.asarray(materials.opacity, np.float64)[
        np.asarray(geometry.face_material, np.int64)]
    from renderlab.registry import SHADING

    methods = object_shading or [o.shading or scene.render.shading for o in scene.objects]
    interpolated = np.array([bool(geometry.object_smooth[i]) and bool(geometry.vertex_normals)
                             and "vertex_normals" in SHADING[m].needs
                             for i, m in enumerate(methods)], np.bool_)
    return (Shadows(groups, geometry, face_opacity, scene.render.shadow_map,
                    object_kinds(scene, geometry), ao, interpolated), True, "; ".join(words))
