"""Area lights taken from a scene object: ``lights[i].from_object`` names an object whose
shape is one planar parallelogram and whose material has an ``emission``; the light is
that parallelogram, placed by the object's transform, with radiance the emission over pi.

Over pi because the course's light units are not radiance: its diffuse term
``Kd IL max(N.L, 0)`` has no 1/pi, so a light of the course's radiance L lights a surface
as a physical emitter of radiance pi L does (Mitsuba's references carry pi for that
reason, ``renderlab/reference/convert.py``). A lamp the camera sees with radiance
``emission`` then lights the scene as a surface of that radiance does, and renderlab, the
textbook reference and the path-traced ones agree on both the lamp and what it lights.

The corners are the shape's, mapped by ``T @ R_k @ ... @ R_1 @ S`` (the convention of
:mod:`renderlab.scene.transform`, written out here because ``scene`` imports ``config``):
the light's rectangle is then the object's own face. A mirroring transform reverses the
corners, as the geometry build reverses a mirrored face's winding, so the light shines to
the side the built face's normal points to.
"""

from __future__ import annotations

import difflib
import math

import numpy as np

from renderlab.tolerances import TOL

__all__ = ["LIGHT_KEYS", "object_corners", "source_problems", "light_rectangle"]

#: The keys of an area light that ``from_object`` supplies.
LIGHT_KEYS = ("center", "u", "v", "radiance")


def _rotation(axis, angle_degrees: float) -> np.ndarray:
    """(3, 3) float64 right-handed rotation (Rodrigues), as ``scene.transform`` builds it."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    a = np.deg2rad(float(angle_degrees))
    c, s = np.cos(a), np.sin(a)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return c * np.eye(3) + s * K + (1.0 - c) * np.outer(k, k)


def _shape_quad(shape):
    """(4, 3) float64 object-space corners of the shape's one quadrilateral, in its
    winding (counter-clockwise seen from the front), or a reason it has none."""
    if shape.type == "plane":
        hx, hz = 0.5 * shape.size[0], 0.5 * shape.size[1]
        # the plane shape's own corner order (renderlab.scene.shapes.plane), facing +y
        return np.array([[-hx, 0.0, -hz], [-hx, 0.0, hz], [hx, 0.0, hz], [hx, 0.0, -hz]])
    if shape.type == "polygons":
        if len(shape.faces) != 1 or len(shape.faces[0]) != 4:
            sizes = ", ".join(str(len(f)) for f in shape.faces[:4])
            more = ", ..." if len(shape.faces) > 4 else ""
            return (f"its polygons shape has {len(shape.faces)} face(s) of {sizes}{more} "
                    f"vertices; a light needs exactly one face of 4")
        return np.asarray([shape.vertices[k] for k in shape.faces[0]], np.float64)
    return (f"its shape is a {shape.type}; a light needs a plane or a polygons shape with "
            f"one 4-vertex face")


def object_corners(obj):
    """The object's quadrilateral in world space, or why it is not one parallelogram.

    Parameters
    ----------
    obj : SceneObject

    Returns
    -------
    (4, 3) float64 or str
        Corners c0..c3 with ``c0 + c2 = c1 + c3`` (to ``TOL.polygon_planarity`` of the
        size), counter-clockwise seen from the side the built face faces; else a reason.
    """
    quad = _shape_quad(obj.shape)
    if isinstance(quad, str):
        return quad
    t = obj.transform
    linear = np.diag(np.asarray(t.scale, dtype=np.float64))
    for rot in t.rotations:
        linear = _rotation(rot.axis, rot.angle) @ linear
    shift = np.asarray(t.translate, dtype=np.float64)
    # the column arithmetic of scene.transform.transform_points, so the corners are the
    # built vertices bit for bit
    c = np.empty_like(quad)
    for r in range(3):
        c[:, r] = (quad[:, 0] * linear[r, 0] + quad[:, 1] * linear[r, 1]
                   + quad[:, 2] * linear[r, 2] + shift[r])
    if np.linalg.det(linear) < 0:
        c = c[[0, 3, 2, 1]]
    size = float(np.linalg.norm(c - c.mean(axis=0), axis=1).max())
    normal = np.cross(c[1] - c[0], c[3] - c[0])
    if not float(np.linalg.norm(normal)) > TOL.degenerate_area * max(size * size, 1e-300):
        return "its face has no area (corners coincide or lie on one line)"
    off = float(np.abs((c - c[0]) @ (normal / np.linalg.norm(normal))).max())
    if off > TOL.polygon_planarity * size:
        return (f"its face is not planar (a corner lies {off:.3g} off the plane of the "
                f"others)")
    skew = float(np.linalg.norm(c[0] + c[2] - c[1] - c[3]))
    if skew > TOL.polygon_planarity * size:
        return (f"its face is not a parallelogram (c0 + c2 - c1 - c3 has length {skew:.3g}, "
                f"not 0); a light is a rectangle center +- u/2 +- v/2")
    return c


def light_rectangle(corners, emission):
    """``center``, ``u``, ``v``, ``radiance`` of the area light on ``corners`` (4, 3):
    u = c1 - c0 and v = c3 - c0, so u x v is the face's normal and
    ``renderlab.scene.lights.area_corners`` gives the corners back; the radiance is
    ``emission / pi`` (the module's docstring says why)."""
    c = np.asarray(corners, np.float64)
    center = tuple(float(x) for x in 0.25 * (c[0] + c[1] + c[2] + c[3]))
    u = tuple(float(x) for x in c[1] - c[0])
    v = tuple(float(x) for x in c[3] - c[0])
    return {"center": center, "u": u, "v": v, "radiance": tuple(float(x) / math.pi for x in emission)}


def source_problems(where: str, name, objects, materials) -> list[str]:
    """Why ``name`` cannot be the light at ``where`` (``lights[i]``), one line each.

    Parameters
    ----------
    where : str
        The light's place, ``lights[i]``.
    name : str
        Its ``from_object``.
    objects : sequence of SceneObject, or of raw mappings
        Validated objects; raw ones (a scene that did not validate): only the name is
        checked.
    materials : mapping or None
        Material name -> Material (None: not checked).
    """
    names = [o.name if hasattr(o, "name") else (o.get("name") if isinstance(o, dict) else None)
             for o in objects]
    names = [n for n in names if isinstance(n, str) and n]
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return [f"{where}.from_object: unknown object {name!r}{hint}; named objects are: "
                f"{', '.join(names) or 'none (give the lamp object a name)'}"]
    obj = next((o for o in objects if getattr(o, "name", None) == name), None)
    if obj is None or materials is None:
        return []
    bad = []
    corners = object_corners(obj)
    if isinstance(corners, str):
        bad.append(f"{where}.from_object: object {name!r} is not one planar parallelogram: "
                   f"{corners}")
    material = materials.get(obj.material)
    if material is not None and not max(material.emission) > 0:
        bad.append(f"{where}.from_object: object {name!r}'s material {obj.material!r} has "
                   f"no emission, so the light would have no radiance; set "
                   f"materials.{obj.material}.emission")
    return bad
