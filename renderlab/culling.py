"""Which objects back-face culling may be applied to (``render.backface_culling``).

Culling is only safe on a closed mesh seen from outside: from inside a closed room, or
through the open side of a bowl, the faces turned away from the eye are the visible ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["cull_objects", "winding_number", "describe_culling", "bounding_spheres",
           "outside_frustum", "reachable_lights", "seen_faces"]


def winding_number(vertices: np.ndarray, faces: np.ndarray, point: np.ndarray) -> float:
    """Generalized winding number of ``point`` w.r.t. a triangle mesh (Jacobson et al. 2013).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    point : (3,) float

    Returns
    -------
    float
        ~1 inside a closed outward-wound mesh, ~0 outside.
    """
    a, b, c = (vertices[faces[:, k]] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
           + np.einsum("ij,ij->i", b, c) * la + np.einsum("ij,ij->i", c, a) * lb)
    return float(np.sum(2.0 * np.arctan2(det, den)) / (4.0 * np.pi))


def cull_objects(geometry, eye: np.ndarray, mode: str, camera=None,
                 transparent: np.ndarray | None = None,
                 reasons: list | None = None) -> np.ndarray:
    """(nobj,) bool: objects whose back faces are removed.

    ``on`` culls every object, ``off`` none, ``auto`` the closed, opaque meshes whose inside
    does not contain the eye and that the near plane does not cut open (bounding-box tests
    first; the winding number only when the eye is inside the box). A transparent object's
    far side shows through its near side, and a mesh opened by the near plane shows its
    inside: culling either would remove visible surfaces.

    Parameters
    ----------
    geometry : Geometry
    eye : (3,) float
    mode : {"auto", "on", "off"}
    camera : CameraModel, optional
        For the near-plane test (skipped when None).
    transparent : (nobj,) bool, optional
        Objects whose material has opacity < 1.
    reasons : list, optional
        Receives one ``(object name, culled, why)`` per object (the plan's backface step).
    """
    n = len(geometry.object_names)
    why = ["open mesh"] * n
    if mode in ("on", "off"):
        out = np.full(n, mode == "on")
        why = [f"backface_culling: {mode}"] * n
    else:
        out = np.zeros(n, bool)
    if mode == "auto" and geometry.object_closed.any():
        if geometry.object_bounds is not None:
            lo, hi = geometry.object_bounds[:, 0], geometry.object_bounds[:, 1]
        else:
            lo, hi = _object_bounds(geometry.vertices, geometry.faces, geometry.face_object, n)
        for i in np.flatnonzero(geometry.object_closed):
            if lo[i, 0] > hi[i, 0]:  # no faces
                why[i] = "no faces"
            elif transparent is not None and transparent[i]:
                why[i] = "transparent: its back shows through"
            elif camera is not None and _cut_by_near_plane(lo[i], hi[i], camera):
                why[i] = "the near plane may cut it open"
            elif np.any(eye < lo[i]) or np.any(eye > hi[i]):
                out[i], why[i] = True, "closed, eye outside its bounding box"
            else:
                faces = geometry.faces[geometry.face_object == i]
                out[i] = abs(winding_number(geometry.vertices, faces, eye)) < 0.5
                why[i] = ("closed, eye outside it (winding number)" if out[i]
                          else "closed, the eye is inside it")
    if reasons is not None:
        reasons.extend(zip(geometry.object_names, out.tolist(), why))
    return out


def describe_culling(reasons) -> str:
    """The backface step's note from :func:`cull_objects`' ``reasons``: which objects
    lose their back faces and why, and why the others keep them."""
    groups: dict = {}
    for name, culled, why in reasons:
        groups.setdefault((culled, why), []).append(name)

    def names(xs):
        return ", ".join(xs[:6]) + (f" and {len(xs) - 6} more" if len(xs) > 6 else "")

    parts = [f"{'culled' if c else 'kept'} {names(xs)} ({w})"
             for (c, w), xs in sorted(groups.items(), key=lambda g: not g[0][0])]
    return "; ".join(parts) if parts else "no objects"


# --------------------------------------------------------------------------- frustum
#: Relative slack of the object frustum test: a sphere counts as outside a plane only when
#: it is farther out than this times the sizes involved (|depth| + radius + near), far
#: above the float64 rounding of the clipper's plane tests, so the object-level test never
#: drops a triangle the per-triangle clipper would have kept.
_FRUSTUM_SLACK = 1e-9


def bounding_spheres(geometry) -> tuple[np.ndarray, np.ndarray]:
    """Each object's bounding sphere: its bounding box's centre and half diagonal.

    Returns
    -------
    centre : (nobj, 3) float64
    radius : (nobj,) float64
        -1 for an object without faces.
    """
    n = len(geometry.object_names)
    if geometry.object_bounds is not None:
        lo, hi = geometry.object_bounds[:, 0], geometry.object_bounds[:, 1]
    else:
        lo, hi = _object_bounds(geometry.vertices, geometry.faces, geometry.face_object, n)
    empty = lo[:, 0] > hi[:, 0]
    # an empty object's bounds are (+inf, -inf): zero them first (no inf - inf warning)
    lo, hi = np.where(empty[:, None], 0.0, lo), np.where(empty[:, None], 0.0, hi)
    centre = (lo + hi) * 0.5
    radius = np.where(empty, -1.0, 0.5 * np.linalg.norm(np.where(empty[:, None], 0.0,
                                                                 hi - lo), axis=1))
    return centre, radius


def outside_frustum(geometry, camera, reasons: list | None = None) -> np.ndarray:
    """(nobj,) bool: objects whose bounding sphere lies wholly outside the view frustum.

    The frustum is the camera's near and far planes and its four side planes (through the
    eye for a perspective camera, parallel for an orthographic one): the planes the
    clipper and the viewport bound every sample by, so an object outside any one of them
    covers no sample and is dropped before rasterization (identical image). A sphere is
    outside a plane when its centre's signed distance beyond the plane exceeds its radius
    (plus :data:`_FRUSTUM_SLACK`); a sphere straddling a plane, or outside the frustum
    only near a corner (outside no single plane), is kept: conservative.

    Parameters
    ----------
    geometry : Geometry
    camera : CameraModel
    reasons : list, optional
        Receives ``(object name, plane)`` for each object dropped (the first plane found,
        of near, far, left, right, bottom, top).
    """
    centre, radius = bounding_spheres(geometry)
    rel = centre - camera.eye
    x, y, d = rel @ camera.right, rel @ camera.up, rel @ camera.forward
    slack = _FRUSTUM_SLACK * (np.abs(d) + np.abs(x) + np.abs(y) + radius + camera.near)
    r = radius + slack
    planes = {"near": camera.near - d, "far": d - camera.far}
    if camera.perspective:
        for name, coord, t in (("left", -x, camera.half_width), ("right", x, camera.half_width),
                               ("bottom", -y, camera.half_height),
                               ("top", y, camera.half_height)):
            planes[name] = (coord - t * d) / np.sqrt(1.0 + t * t)
    else:
        for name, coord, t in (("left", -x, camera.half_width), ("right", x, camera.half_width),
                               ("bottom", -y, camera.half_height),
                               ("top", y, camera.half_height)):
            planes[name] = coord - t
    out = np.zeros(len(radius), bool)
    first = [None] * len(radius)
    for name, dist in planes.items():
        beyond = (dist > r) & (radius >= 0)
        for i in np.flatnonzero(beyond & ~out):
            first[i] = name
        out |= beyond
    if reasons is not None:
        reasons.extend((geometry.object_names[i], first[i]) for i in np.flatnonzero(out))
    return out


# --------------------------------------------------------------------------- lights
#: Relative margin of the light test: a surface point counts as facing away from a light
#: only when N.(p_light - P) < -this * |N| (|p_light - P| + |P|), far above the float64
#: rounding with which the shading kernels interpolate P and N and form N.L (a few ulps
#: of |P|), so a light the test drops gets N.L <= 0 in every kernel.
_LIGHT_MARGIN = 1e-9


@njit(cache=True)
def _facing(nx, ny, nz, dx, dy, dz, scale2):
    """N.D > -margin |N| sqrt(scale2) or nearly: the light may be on N's side (N.L > 0
    possible). Without square roots: for N.D < 0 the test is (N.D)^2 < margin^2 |N|^2
    scale2, with scale2 = 2 (|D|^2 + |P|^2) >= (|D| + |P|)^2 (so it keeps a light at
    least as often as the margin says)."""
    nn2 = nx * nx + ny * ny + nz * nz
    if nn2 == 0.0:
        return False     # a zero normal lights nothing (the kernels fall back to the face's)
    dot = nx * dx + ny * dy + nz * dz
    if dot >= 0.0:
        return True
    return dot * dot < _LIGHT_MARGIN * _LIGHT_MARGIN * nn2 * scale2


@njit(cache=True)
def _towards_light(kind, lx, ly, lz, px, py, pz):
    """D, from the point P towards the light (``kind`` 0: a point light at (lx, ly, lz);
    else a parallel light travelling along it), and :func:`_facing`'s ``scale2`` there."""
    if kind == 0:
        dx, dy, dz = lx - px, ly - py, lz - pz
    else:
        dx, dy, dz = -lx, -ly, -lz
    return dx, dy, dz, 2.0 * (dx * dx + dy * dy + dz * dz + px * px + py * py + pz * pz)


@njit(cache=True)
def _light_reaches(kind, lx, ly, lz, verts, vnorms, faces, face_polygon, pnormals,
                   pcentroids, mask, perspective, eye, forward):
    """True when the light may give some kept face a positive N.L (see
    :func:`reachable_lights`); ``kind`` 0 point at (lx, ly, lz), 1 directional travelling
    along it."""
    ex, ey, ez = eye[0], eye[1], eye[2]
    fwx, fwy, fwz = forward[0], forward[1], forward[2]
    for f in range(faces.shape[0]):
        if not mask[f]:
            continue
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        ox, oy, oz = verts[i0, 0], verts[i0, 1], verts[i0, 2]
        e1x, e1y, e1z = verts[i1, 0] - ox, verts[i1, 1] - oy, verts[i1, 2] - oz
        e2x, e2y, e2z = verts[i2, 0] - ox, verts[i2, 1] - oy, verts[i2, 2] - oz
        fx = e1y * e2z - e1z * e2y
        fy = e1z * e2x - e1x * e2z
        fz = e1x * e2y - e1y * e2x
        if perspective:
            vx, vy, vz = ex - ox, ey - oy, ez - oz
        else:
            vx, vy, vz = -fwx, -fwy, -fwz
        fv = fx * vx + fy * vy + fz * vz
        if fv * fv <= 1e-18 * (fx * fx + fy * fy + fz * fz) * (vx * vx + vy * vy + vz * vz):
            return True                  # edge-on: the kernels' side is a rounding call
        side = -1.0 if fv < 0.0 else 1.0
        # the oriented normals a kernel may light this face with: the face's, its
        # vertices' (Phong, fast Phong and Gouraud interpolate them with convex weights)
        for c in range(3):
            v = faces[f, c]
            dx, dy, dz, scale2 = _towards_light(kind, lx, ly, lz, verts[v, 0], verts[v, 1],
                                                verts[v, 2])
            if _facing(side * fx, side * fy, side * fz, dx, dy, dz, scale2):
                return True
            for k in range(3):
                w = faces[f, k]
                if _facing(side * vnorms[w, 0], side * vnorms[w, 1], side * vnorms[w, 2],
                           dx, dy, dz, scale2):
                    return True
        # flat shading: the polygon's normal at its centroid, oriented towards the eye there
        p = face_polygon[f]
        cx, cy, cz = pcentroids[p, 0], pcentroids[p, 1], pcentroids[p, 2]
        nx, ny, nz = pnormals[p, 0], pnormals[p, 1], pnormals[p, 2]
        if perspective:
            vx, vy, vz = ex - cx, ey - cy, ez - cz
        nv = nx * vx + ny * vy + nz * vz
        if nv * nv <= 1e-18 * (nx * nx + ny * ny + nz * nz) * (vx * vx + vy * vy + vz * vz):
            return True
        s = -1.0 if nv < 0.0 else 1.0
        dx, dy, dz, scale2 = _towards_light(kind, lx, ly, lz, cx, cy, cz)
        if _facing(s * nx, s * ny, s * nz, dx, dy, dz, scale2):
            return True
    return False


def seen_faces(fragments, geometry) -> np.ndarray:
    """(nf,) bool: the faces some sample of ``fragments`` sees, its fragment lists' too:
    the only faces any shading method lights (Gouraud its vertices, flat its polygons)."""
    from renderlab.shading.illumination import visible_face_mask

    seen = visible_face_mask(np.ascontiguousarray(fragments.prim, np.int32),
                             len(geometry.faces)).view(np.bool_)
    if fragments.lists is not None:
        seen[fragments.lists.frag_face] = True
    return seen


def reachable_lights(lights, geometry, camera, face_mask=None, reasons: list | None = None):
    """(nlights,) bool: the scene lights that may light a visible surface.

    A light is dropped (False) when it cannot change any pixel:

    * its intensity (an area light's radiance) is zero in every channel; or
    * it is a point, directional or area light behind every visible face: for every face
      some sample sees (``face_mask``, :func:`seen_faces`), oriented to the
      side the eye sees as the shading kernels orient it (the face plane's side for Phong,
      fast Phong and Gouraud, the polygon normal at its centroid for flat shading), every
      normal a kernel may light the face with - the face normal, the three vertex normals
      (their convex combinations cover Phong's and fast Phong's interpolated normals) and
      the polygon normal - has N.(p_light - P) < 0 at all three corners P (for a
      directional light, N.(-direction) < 0). N.L is then negative at every point of the
      face for every interpolation (N.L is a sum of such products with non-negative
      weights), and the model gives the light no diffuse and no specular term there. An
      area light is dropped when all its sub-lights are, and with ``sampling: exact``
      (whose diffuse term integrates the whole rectangle) when its four corners are too:
      the rectangle is their convex hull. Edge-on faces keep every light.

    A light that contributes exactly 0 everywhere adds +0.0 to the kernels' sums, so
    dropping it leaves the image bit-identical. Ambient lights are always kept.

    Parameters
    ----------
    lights : sequence of light models (``scene.lights``)
    geometry : Geometry
    camera : CameraModel
    face_mask : (nf,) bool or None
        The faces that count (the visible ones, :func:`seen_faces`); None: all.
    reasons : list, optional
        Receives ``(index, type, why)`` per dropped light.
    """
    from renderlab.scene.lights import area_corners, area_sub_lights

    nf = len(geometry.faces)
    mask = (np.ones(nf, np.bool_) if face_mask is None
            else np.ascontiguousarray(face_mask, np.bool_))
    args = None
    keep = np.ones(len(lights), bool)
    for i, light in enumerate(lights):
        if light.type == "ambient":
            continue
        power = light.radiance if light.type == "area" else light.intensity
        if not np.any(np.asarray(power, np.float64) != 0.0):
            keep[i] = False
            if reasons is not None:
                reasons.append((i, light.type, "zero intensity"))
            continue
        if light.type == "point":
            where = [(0, np.asarray(light.position, np.float64))]
        elif light.type == "directional":
            d = np.asarray(light.direction, np.float64)
            where = [(1, d / np.linalg.norm(d))]
        elif light.type == "area":
            where = [(0, p) for p in area_sub_lights(light.center, light.u, light.v,
                                                     light.radiance, light.samples)[0]]
            if light.sampling == "exact":
                where += [(0, p) for p in area_corners(light.center, light.u, light.v)]
        else:
            continue
        if args is None:   # as the geometry holds them (int32 indices): no copies
            args = (np.ascontiguousarray(geometry.vertices, np.float64),
                    np.ascontiguousarray(geometry.normals, np.float64),
                    np.ascontiguousarray(geometry.faces),
                    np.ascontiguousarray(geometry.face_polygon),
                    np.ascontiguousarray(geometry.polygon_normals, np.float64).reshape(-1, 3),
                    np.ascontiguousarray(geometry.polygon_centroids,
                                         np.float64).reshape(-1, 3),
                    mask, bool(camera.perspective),
                    np.ascontiguousarray(camera.eye, np.float64),
                    np.ascontiguousarray(camera.forward, np.float64))
        if not mask.any() or not any(_light_reaches(k, float(p[0]), float(p[1]), float(p[2]),
                                                     *args) for k, p in where):
            keep[i] = False
            if reasons is not None:
                reasons.append((i, light.type, "no visible face" if not mask.any() else
                                "behind every visible face"))
    return keep


def _cut_by_near_plane(lo: np.ndarray, hi: np.ndarray, camera) -> bool:
    """True when some corner of the box lies nearer than the near plane (the box can be
    cut open by near clipping; conservative)."""
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    return bool(((corners - camera.eye) @ camera.forward).min() < camera.near)


@njit(cache=True)
def _object_bounds(vertices, faces, face_object, n):
    """(n, 3) lower and upper corners of each object's bounding box (lo > hi if empty)."""
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    for f in range(faces.shape[0]):
        o = face_object[f]
        for k in range(3):
            v = faces[f, k]
            for c in range(3):
                x = vertices[v, c]
                if x < lo[o, c]:
                    lo[o, c] = x
                if x > hi[o, c]:
                    hi[o, c] = x
    return lo, hi


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
