"""Scene + Geometry -> a ``mi.load_dict`` dictionary with units matched to the course's.

Shapes get the ids ``o<object>_<part>`` (``textbook_integrator.object_index_of_id``), so
every Mitsuba shape maps back to its scene object. ``textbook`` converts each object's part
of the merged :class:`~renderlab.scene.geometry.Geometry` into one ``mi.Mesh`` (vertex
normals for smooth objects, face normals for faceted ones); ``analytic`` uses Mitsuba's
exact ``sphere`` / ``rectangle`` / ``cube`` / ``cylinder`` + ``disk`` where the object's
transform allows it, else the mesh; the path-traced kinds (``physical``, ``direct``) add
emitters carrying pi times the course's intensities (``docs/design.md``) and
the BSDFs of ``textbook_bsdf``, and give each object whose material has an ``emission``
an ``area`` emitter of that radiance, unscaled: the camera sees an emitter's radiance as
its pixel value, with no BSDF (and no 1/pi) in between. Mitsuba's area emitter sends light
from the front of each face only (the side its normal points to); renderlab's emission is
seen from both sides. An object that is an area light (``from_object``) is that light's
only emitter: the light's radiance is the emission over pi in the course's units
(``renderlab/config/light_objects.py``), which is the emission itself in Mitsuba's, so
the camera sees the lamp and the scene is lit as in renderlab.

Call these functions only in the process that renders, after ``variant.import_mitsuba``.
"""

from __future__ import annotations

import math

import numpy as np

from renderlab.config.schema import PATH_TRACED_KINDS
from renderlab.errors import RenderlabError
from renderlab.reference.textbook_bsdf import register as register_bsdf, textbook_bsdf_dict
from renderlab.reference.textbook_integrator import TextbookSetup
from renderlab.scene.camera import CameraModel
from renderlab.scene.transform import rotation_matrix, transform_matrix

__all__ = ["object_matrix", "object_mesh_arrays", "sensor_dict", "scene_dict",
           "textbook_setup", "camera_to_world", "check_path_traced", "shows_emitters",
           "light_objects"]


# --------------------------------------------------------------------------- transforms
def _parts(transform):
    """(scale (3,), rotation (3, 3), translate (3,)) of a schema ``Transform``."""
    r = np.eye(3)
    for rot in transform.rotations:
        r = rotation_matrix(rot.axis, rot.angle) @ r
    return np.asarray(transform.scale, float), r, np.asarray(transform.translate, float)


def object_matrix(transform) -> np.ndarray:
    """(4, 4) float64 object-to-world (``renderlab.scene.transform``'s convention)."""
    return transform_matrix(transform)


def _affine(rs=np.eye(3), t=(0.0, 0.0, 0.0)) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rs
    m[:3, 3] = t
    return m


# --------------------------------------------------------------------------- camera
def camera_to_world(camera: CameraModel) -> np.ndarray:
    """(4, 4) Mitsuba sensor to_world: look_at(eye, eye + forward, up), and for orthographic
    cameras a scale by ``half_width`` (Mitsuba's view spans x in [-1, 1], y in
    [-1/aspect, 1/aspect], so the uniform scale gives +-half_height = +-half_width/aspect)."""
    f, u = camera.forward, camera.up
    left = np.cross(u, f)  # Mitsuba's look_at frame: columns (left, up, dir)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = left, u, f, camera.eye
    if not camera.perspective:
        m = m @ np.diag([camera.half_width, camera.half_width, 1.0, 1.0])
    return m


def sensor_dict(mi, camera: CameraModel, *, spp: int = 1, pixel_centres: bool = False) -> dict:
    """Mitsuba sensor: box filter, RGBA float film, stratified sampler.

    ``pixel_centres`` gives exactly one ray through each pixel centre (no jitter).
    """
    sensor = {
        "type": "perspective" if camera.perspective else "orthographic",
        "near_clip": float(camera.near), "far_clip": float(camera.far),
        "to_world": mi.ScalarTransform4f(camera_to_world(camera)),
        "film": {"type": "hdrfilm", "width": int(camera.width), "height": int(camera.height),
                 "rfilter": {"type": "box"}, "pixel_format": "rgba",
                 "component_format": "float32"},
        "sampler": ({"type": "stratified", "sample_count": 1, "jitter": False} if pixel_centres
                    else {"type": "stratified", "sample_count": int(spp)}),
    }
    if camera.perspective:
        sensor["fov"] = math.degrees(2.0 * math.atan(camera.half_width))
        sensor["fov_axis"] = "x"
    return sensor


# --------------------------------------------------------------------------- shapes
def object_mesh_arrays(geometry, index: int):
    """One object's triangles out of the merged geometry.

    Returns
    -------
    vertices : (k, 3) float32
    faces : (m, 3) uint32
    normals : (k, 3) float32
    """
    fid = geometry.object_faces(index)
    faces = geometry.faces[fid]
    used, inverse = np.unique(faces.ravel(), return_inverse=True)
    return (geometry.vertices[used].astype(np.float32),
            inverse.reshape(-1, 3).astype(np.uint32),
            geometry.normals[used].astype(np.float32))


def _mesh(mi, name: str, geometry, index: int, bsdf, emitter=None):
    v, f, n = object_mesh_arrays(geometry, index)
    smooth = bool(geometry.object_smooth[index])
    props = mi.Properties()
    props["bsdf"] = bsdf
    if emitter is not None:
        props["emitter"] = emitter
    if not smooth:
        props["face_normals"] = True
    mesh = mi.Mesh(name, len(v), len(f), props, has_vertex_normals=smooth)
    params = mi.traverse(mesh)
    params["vertex_positions"] = type(params["vertex_positions"])(v.ravel())
    params["faces"] = type(params["faces"])(f.ravel())
    if smooth:  # same update, or Mitsuba recomputes the normals
        params["vertex_normals"] = type(params["vertex_normals"])(n.ravel())
    params.update()
    return mesh


_ROT_Z_TO_Y = rotation_matrix((1, 0, 0), -90.0)   # +z -> +y
_ROT_Z_TO_NY = rotation_matrix((1, 0, 0), 90.0)   # +z -> -y


def _analytic(mi, obj, index: int, bsdf) -> dict | None:
    """Exact Mitsuba shapes for one object, or None where only the mesh is right."""
    s, r, t = _parts(obj.transform)
    kind = obj.shape.type
    m = object_matrix(obj.transform)
    tw = mi.ScalarTransform4f
    if np.any(s <= 0):
        return None
    if kind in ("sphere", "uv_sphere"):
        if not np.allclose(s, s[0], rtol=1e-12):
            return None
        return {f"o{index}_0": {"type": "sphere", "center": [float(c) for c in t],
                                "radius": float(s[0]), "bsdf": bsdf}}
    if kind == "plane":
        sx, sz = obj.shape.size
        local = _affine(_ROT_Z_TO_Y @ np.diag([sx / 2, sz / 2, 1.0]))
        return {f"o{index}_0": {"type": "rectangle", "to_world": tw(m @ local), "bsdf": bsdf}}
    if kind == "cube":
        return {f"o{index}_0": {"type": "cube", "to_world": tw(m), "bsdf": bsdf}}
    if kind == "cylinder":
        if not math.isclose(s[0], s[2], rel_tol=1e-12):
            return None
        rt = _affine(r, t)
        p0, p1 = (rt @ [0, -s[1], 0, 1])[:3], (rt @ [0, s[1], 0, 1])[:3]
        out = {f"o{index}_0": {"type": "cylinder", "p0": [float(c) for c in p0],
                               "p1": [float(c) for c in p1], "radius": float(s[0]),
                               "bsdf": bsdf}}
        if obj.shape.caps:
            disk = np.diag([s[0], s[0], 1.0])
            top = rt @ _affine(_ROT_Z_TO_Y @ disk, (0, s[1], 0))
            bottom = rt @ _affine(_ROT_Z_TO_NY @ disk, (0, -s[1], 0))
            out[f"o{index}_1"] = {"type": "disk", "to_world": tw(top), "bsdf": bsdf}
            out[f"o{index}_2"] = {"type": "disk", "to_world": tw(bottom), "bsdf": bsdf}
        return out
    return None


def _bsdf(mi, material, specular: str, traced: bool):
    """The shape's BSDF: only path tracing reads it (the textbook integrator has tables)."""
    if traced and any(c > 0 for c in material.ks):
        register_bsdf()
        d = textbook_bsdf_dict(material.kd, material.ks, material.shininess, specular)
    else:
        d = {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {
            "type": "rgb", "value": [float(c) for c in material.kd]}}}
    if material.opacity < 1.0:
        d = {"type": "mask", "opacity": float(material.opacity), "bsdf": d}
    return mi.load_dict(d)


# --------------------------------------------------------------------------- lights
def _rgb(value, scale=1.0) -> dict:
    return {"type": "rgb", "value": [float(c) * scale for c in value]}


def _emitters(mi, lights) -> dict:
    """Mitsuba emitters for the path-traced kinds (pi times the course's units; no
    ambient)."""
    out = {}
    for i, light in enumerate(lights):
        if getattr(light, "from_object", None) is not None:
            continue  # the object's own area emitter (scene_dict)
        if light.type == "point":
            a0, a1, a2 = light.attenuation
            if a0 != 0 or a1 != 0:
                raise RenderlabError(
                    f"lights[{i}].attenuation {list(light.attenuation)}: reference.kind "
                    "physical or direct needs inverse-square attenuation [0, 0, a2]; use kind "
                    "textbook")
            out[f"light{i}"] = {"type": "point", "position": [float(c) for c in light.position],
                                "intensity": _rgb(light.intensity, math.pi / a2)}
        elif light.type == "directional":
            out[f"light{i}"] = {"type": "directional",
                                "direction": [float(c) for c in light.direction],
                                "irradiance": _rgb(light.intensity, math.pi)}
        elif light.type == "area":
            u, v, c = (np.asarray(x, float) for x in (light.u, light.v, light.center))
            n = np.cross(u, v)
            m = np.eye(4)
            m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = u / 2, v / 2, n / np.linalg.norm(n), c
            out[f"light{i}"] = {"type": "rectangle", "to_world": mi.ScalarTransform4f(m),
                                "bsdf": {"type": "null"},
                                "emitter": {"type": "area",
                                            "radiance": _rgb(light.radiance, math.pi)}}
    return out


def _emissive(scene) -> list[str]:
    """Names of the materials some object uses that have an emission."""
    used = {o.material for o in scene.objects}
    return [m for m in scene.materials if m in used and max(scene.materials[m].emission) > 0]


def shows_emitters(scene, kind: str) -> bool:
    """Whether the path tracer shows the camera the emitters it hits: only where some
    object glows, since the rectangles of area lights are emitters too and renderlab draws
    no lights."""
    return kind in PATH_TRACED_KINDS and bool(_emissive(scene))


def check_path_traced(scene, kind: str) -> None:
    """Refuse what the path-traced kinds cannot render like renderlab (before any worker).

    Raises
    ------
    RenderlabError
        One line per problem: an area light beside an emissive material (the camera would
        see the light's rectangle; a light from an object is that object), a see-through material under ``kind: direct`` (its
        two bounces end at the surface behind).
    """
    if kind not in PATH_TRACED_KINDS:
        return
    bad = []
    glowing = _emissive(scene)
    if glowing:
        bad += [f"lights[{i}]: reference.kind {kind} shows emissive materials "
                f"({', '.join(glowing)}) to the camera, and would show this area light's "
                f"rectangle too; use kind textbook, a point light in its place, or make "
                f"the light an emissive object (from_object)"
                for i, light in enumerate(scene.lights)
                if light.type == "area" and light.from_object is None]
    if kind == "direct":
        used = {o.material for o in scene.objects}
        bad += [f"materials.{m}.opacity: reference.kind direct stops at depth 2, so nothing "
                f"behind a see-through surface is lit; use kind physical (max_depth of 3 "
                f"per layer) or textbook"
                for m, mat in scene.materials.items() if m in used and mat.opacity < 1.0]
    if bad:
        raise RenderlabError("\n".join(bad))


def textbook_setup(scene, geometry) -> TextbookSetup:
    """The integrator's tables from ``scene.lights`` / ``scene.materials`` (course units)."""
    mats = [scene.materials[o.material] for o in scene.objects]
    amb = np.zeros(3)
    pts, dirs, areas, sources = [], [], [], []
    shadowed = {"point": [], "directional": [], "area": []}
    for light in scene.lights:
        if light.type == "ambient":
            amb += light.intensity
            continue
        if light.type == "point":
            pts.append((light.position, light.intensity, light.attenuation, (0.0, 0.0, 0.0)))
        elif light.type == "directional":
            d = np.asarray(light.direction, float)
            dirs.append((d / np.linalg.norm(d), light.intensity))
        elif light.type == "area":
            areas.append((light.center, light.u, light.v, light.radiance))
            sources.append(_object_index(scene, light.from_object))
        shadowed[light.type].append(shadow_mode(scene, light) != "none")

    def cols(rows, k):
        return [np.asarray([r[j] for r in rows], float).reshape(-1, 3) for j in range(k)]

    pp, pi_, pa, pn = cols(pts, 4)
    dd, di = cols(dirs, 2)
    ac, au, av, ar = cols(areas, 4)
    return TextbookSetup(
        ambient=amb,
        ka=np.asarray([m.ambient for m in mats], float).reshape(-1, 3),
        kd=np.asarray([m.kd for m in mats], float).reshape(-1, 3),
        ks=np.asarray([m.ks for m in mats], float).reshape(-1, 3),
        shininess=np.asarray([m.shininess for m in mats], float),
        opacity=np.asarray([m.opacity for m in mats], float),
        specular=scene.render.specular,
        point_position=pp, point_intensity=pi_, point_attenuation=pa, point_normal=pn,
        dir_direction=dd, dir_intensity=di,
        area_center=ac, area_u=au, area_v=av, area_radiance=ar,
        point_shadowed=np.asarray(shadowed["point"], bool),
        dir_shadowed=np.asarray(shadowed["directional"], bool),
        area_shadowed=np.asarray(shadowed["area"], bool),
        area_source=np.asarray(sources, int),
        occlusion_distance=_occlusion_distance(scene),
        emission=(np.asarray([m.emission for m in mats], float).reshape(-1, 3)
                  if any(max(m.emission) > 0 for m in mats) else None))


def _object_index(scene, name) -> int:
    """The index of the object called ``name``; -1 for None."""
    if name is None:
        return -1
    return next(i for i, o in enumerate(scene.objects) if o.name == name)


def light_objects(scene) -> set:
    """Indices of the objects that are area lights (``from_object``)."""
    return {_object_index(scene, light.from_object) for light in scene.lights
            if getattr(light, "from_object", None) is not None}


def _occlusion_distance(scene):
    ao = scene.render.ambient_occlusion
    if ao is None:
        return None
    return float("inf") if ao.distance is None else float(ao.distance)


def shadow_mode(scene, light) -> str:
    """The light's shadow mode: its own ``shadows``, else ``render.shadows``."""
    own = getattr(light, "shadows", None)
    return own if own is not None else scene.render.shadows


# --------------------------------------------------------------------------- scene
def scene_dict(mi, scene, geometry, camera: CameraModel, *, kind: str | None = None,
               spp: int = 1, pixel_centres: bool = False, emitters: bool = True):
    """The Mitsuba scene for one reference job.

    Parameters
    ----------
    mi : module
        ``mitsuba`` with its variant set.
    scene : renderlab.config.schema.Scene
    geometry : renderlab.scene.geometry.Geometry
    camera : CameraModel
    kind : {"textbook", "analytic", "physical", "direct"}, optional
        Defaults to ``scene.reference.kind``.
    spp : int
        Sampler count (a perfect square: the stratified sampler rounds up).
    pixel_centres : bool
        One un-jittered ray per pixel centre.
    emitters : bool
        Add the lights and the emissive objects' area emitters (path-traced kinds only;
        the textbook integrator reads its own tables).

    Returns
    -------
    scene : dict
        For ``mi.load_dict``.
    parts : dict
        Which objects became exact shapes: ``{"analytic": [index, ...], "mesh": [...]}``.
    """
    kind = kind or scene.reference.kind
    traced = kind in PATH_TRACED_KINDS
    d = {"type": "scene", "sensor": sensor_dict(mi, camera, spp=spp, pixel_centres=pixel_centres)}
    exact, meshed = [], []
    for i, obj in enumerate(scene.objects):
        material = scene.materials[obj.material]
        bsdf = _bsdf(mi, material, scene.render.specular, traced)
        shapes = _analytic(mi, obj, i, bsdf) if kind == "analytic" else None
        if shapes is not None:
            d.update(shapes)
            exact.append(i)
        elif len(geometry.object_faces(i)):
            # a lamp's light (emission / pi, course units) times pi is its emission
            glow = (mi.load_dict({"type": "area", "radiance": _rgb(material.emission)})
                    if traced and emitters and max(material.emission) > 0 else None)
            d[f"o{i}_0"] = _mesh(mi, f"o{i}_0", geometry, i, bsdf, glow)
            meshed.append(i)
    if traced and emitters:
        d.update(_emitters(mi, scene.lights))
    return d, {"analytic": exact, "mesh": meshed}
