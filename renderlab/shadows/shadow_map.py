"""Shadow maps: the depth buffer turned towards the light.

A light's map is renderlab's own depth buffer (``VISIBILITY["zbuffer"]``, one sample per
texel at its centre) rendered from the light with nothing culled, since both sides of an
open surface cast shadows. A point is lit when no surface in the map is nearer the light
than the point itself, less a bias:

* point lights (and an area light's sub-lights): a cube map, six 90-degree perspective
  depth maps around the light, one per axis direction; a point is looked up in the face
  of its direction's largest component, and a face is drawn only when a lookup first
  falls in it;
* directional lights: one orthographic map along the light's travel direction, fitted to
  the bounding box of the scene's triangles.

Depths compared are distances along the map's axis (the FragmentBuffer's view depth). A
texel holds one depth, so every face is opaque in a map: a see-through face (opacity < 1)
casts a full shadow here, where shadow rays let ``1 - opacity`` of the light through.

Bias (slope-scaled, from the map's resolution). A texel at the receiver's depth z spans
``t(z) = 2 z / size`` (cube faces) or ``t = 2 h / size`` (the orthographic map, half-width
h) across the axis. Compared with a texel centre ``r`` texels away from where the point
projects, the receiver's own plane can be nearer the light by at most ``t r s``, where
``s = |N_perp| / |N.w|`` is its depth gradient over the map (N_perp: N's part across the
axis, w = (x / z, y / z, 1) the point's direction in the face's frame; ``s = tan`` of the
angle between N and L on the axis and for the orthographic map). The bias of each
comparison is therefore ``t (1 + r min(s, TOL.shadow_max_slope))``: one texel for the
depth's rounding and rasterization, plus the receiver's slope across the distance
actually looked across. A convex mesh seen from a light lies behind each facet facing
it, so with geometric normals its lit facets never shadow themselves; smooth shading
normals deviate from the facets by up to the tessellation's angle and make the bound
approximate near the terminator. The price of a bias: an occluder less than the bias in
front of a receiver (a thin wall at grazing light, the far side of a sphere near its
terminator) does not shadow it.

Percentage-closer filtering: a box of ``pcf x pcf`` texels, the block whose centre is
nearest the point's projection (pcf = 1: the texel it falls in), each comparison weighted
equally; the visible fraction is the share of lit comparisons (multiples of 1 / pcf^2).
On a cube face the box is clamped to the face: within pcf / 2 texels of a cube edge it
reads the edge texels again instead of the neighbouring face.

Geometry nearer a point light than its cube map's near plane (``TOL.shadow_near_fraction``
of the far one) casts nothing; points outside the orthographic map (which covers every
triangle) get visibility 1. Points whose N.L <= 0 (a light behind the surface, or a zero
normal, or a point at the light) get visibility 1: the illumination model adds nothing
from that light there, so no map is read for them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for
from renderlab.errors import RenderlabError
from renderlab.scene.camera import CameraModel
from renderlab.tolerances import TOL

__all__ = ["ShadowMaps", "CUBE_FACES"]

#: Cube-map faces: forward axis and an up hint, in the order +x, -x, +y, -y, +z, -z (the
#: face of a direction is ``2 * axis + (component < 0)``).
CUBE_FACES = (((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)),
              ((0, 1, 0), (0, 0, -1)), ((0, -1, 0), (0, 0, 1)),
              ((0, 0, 1), (0, 1, 0)), ((0, 0, -1), (0, 1, 0)))

_MAX_SLOPE = TOL.shadow_max_slope
_FILTER = ("box: pcf x pcf texels around the point's projection, equal weights; clamped to "
           "a cube face")
_BIAS_RULE = ("t (1 + r min(s, max_slope)): t the texel's width at the receiver "
              "(cube: 2 z / size, orthographic: 2 h / size), r the compared texel's distance "
              "in texels from the point's projection, s = |N_perp| / |N.w| the receiver's "
              "depth slope over the map (tan of the angle between N and L on the axis)")


def _frame(forward, up_hint):
    """(3, 3) float64 rows right, up, forward, as :func:`camera_from_config` builds them."""
    f = np.asarray(forward, np.float64)
    f = f / np.linalg.norm(f)
    right = np.cross(f, np.asarray(up_hint, np.float64))
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(right, f), f])


def _up_hint(direction):
    """An axis far from parallel to ``direction``: the one of its smallest component."""
    hint = np.zeros(3)
    hint[int(np.argmin(np.abs(direction)))] = 1.0
    return hint


def _whole(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _check_points(points, normals, where: str):
    points = np.ascontiguousarray(points, np.float64)
    normals = np.ascontiguousarray(normals, np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or normals.shape != points.shape:
        raise RenderlabError(f"{where}: points and normals must both be (n, 3), got "
                             f"{points.shape} and {normals.shape}")
    return points, normals


class ShadowMaps:
    """The shadow maps of one render, rendered on first use and kept per light.

    Parameters
    ----------
    geometry : renderlab.scene.geometry.Geometry
        Every triangle of it casts shadows (nothing is culled).
    size : int
        Texels along each side of every map (a cube map has six).
    pcf : int
        Side of the percentage-closer filter's box, in texels (1: a single lookup).
    """

    def __init__(self, geometry, size: int, pcf: int):
        if not _whole(size) or size < 1:
            raise RenderlabError(f"shadow_map.size: a whole number of texels >= 1, not "
                                 f"{size!r}; 1024 is a common choice")
        if not _whole(pcf) or not 1 <= pcf <= size:
            raise RenderlabError(f"shadow_map.pcf: a whole number of texels from 1 to the "
                                 f"map's size {size}, not {pcf!r}; 1 is a single lookup, 3 a "
                                 f"3 x 3 box")
        self.geometry = geometry
        self.size = int(size)
        self.pcf = int(pcf)
        faces = np.asarray(geometry.faces)
        if len(faces):
            used = np.asarray(geometry.vertices, np.float64)[faces.ravel()]
            self._box = np.stack([used.min(axis=0), used.max(axis=0)])
        else:
            self._box = None
        self._maps: dict = {}
        self._pending: dict = {}
        self._records: list = []

    # ------------------------------------------------------------------ the maps
    def _corners(self):
        lo, hi = self._box
        return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                         for i in (0, 1) for j in (0, 1) for k in (0, 1)])

    def _render(self, cameras, skip: int = -1):
        """(len(cameras), size, size) float32: each camera's view depth, +inf uncovered;
        the faces of object ``skip`` (>= 0) are left out."""
        from renderlab.registry import VISIBILITY

        zbuffer = VISIBILITY["zbuffer"]
        keep = None if skip < 0 else np.asarray(self.geometry.face_object) != skip
        out = np.empty((len(cameras), self.size, self.size), np.float32)
        for k, cam in enumerate(cameras):
            out[k] = zbuffer(self.geometry, cam, keep, 1).depth[:, :, 0]
        return out

    def _camera(self, kind, eye, frame, half, near, far):
        return CameraModel(kind=kind, eye=np.asarray(eye, np.float64), forward=frame[2],
                           right=frame[0], up=frame[1], width=self.size, height=self.size,
                           half_width=float(half), half_height=float(half),
                           near=float(near), far=float(far))

    def _cube(self, position, skip: int = -1):
        key = ("point", skip) + tuple(float(x) for x in position)
        if key not in self._maps:
            eye = np.asarray(position, np.float64)
            corners = self._corners()
            far = float(np.linalg.norm(corners - eye, axis=1).max()) * 1.01
            # a light outside the box has no geometry nearer than the box
            gap = float(np.linalg.norm(eye - np.clip(eye, *self._box)))
            far = far if far > 0 else 1.0
            near = max(far * TOL.shadow_near_fraction, 0.5 * gap)
            frames = np.stack([_frame(f, u) for f, u in CUBE_FACES])
            # faces are drawn when a lookup first falls in them (a light above a floor
            # needs one or two of the six): +inf until then
            depth = np.full((6, self.size, self.size), np.inf, np.float32)
            self._maps[key] = (depth, frames, eye, True, 1.0)
            self._pending[key] = (np.zeros(6, np.bool_), near, far)
            texel = 2.0 / self.size
            self._records.append({
                "light": "point", "position": [float(x) for x in eye], "maps": 0,
                **({"without_object": skip} if skip >= 0 else {}), "near": near, "far": far,
                "bias": {"texel_per_unit_depth": texel, "constant_texels": 1.0,
                         "max_slope": _MAX_SLOPE,
                         "max_at_unit_depth": texel * (1.0 + self._reach() * _MAX_SLOPE)}})
        return self._maps[key]

    def _draw_faces(self, position, points, skip: int = -1):
        """Draw the cube faces of the light at ``position`` that ``points`` fall in."""
        key = ("point", skip) + tuple(float(x) for x in position)
        depth, frames, eye, _, _ = self._maps[key]
        drawn, near, far = self._pending[key]
        rel = np.asarray(points, np.float64) - eye
        axis = np.abs(rel).argmax(axis=1)
        face = 2 * axis + (rel[np.arange(len(rel)), axis] < 0)
        need = [f for f in np.unique(face) if not drawn[f]]
        if need:
            depth[need] = self._render([self._camera("perspective", eye, frames[f], 1.0,
                                                     near, far) for f in need], skip)
            drawn[need] = True
            record = next(r for r in self._records if r.get("position") == list(eye)
                          and r.get("without_object", -1) == skip)
            record["maps"] = int(drawn.sum())

    def _directional(self, direction):
        d = np.asarray(direction, np.float64)
        d = d / np.linalg.norm(d)
        key = ("directional",) + tuple(float(x) for x in d)
        if key not in self._maps:
            frame = _frame(d, _up_hint(d))
            centre = self._box.mean(axis=0)
            rel = self._corners() - centre
            radius = float(np.linalg.norm(rel, axis=1).max()) or 1.0
            # the box's corners, seen along d, fill the map with a thousandth to spare
            half = float(np.abs(rel @ frame[:2].T).max()) * 1.001 or radius
            eye = centre - 2.0 * radius * d
            depth = self._render([self._camera("orthographic", eye, frame, half,
                                               0.5 * radius, 3.5 * radius)])
            self._maps[key] = (depth, frame[None], eye, False, half)
            texel = 2.0 * half / self.size
            self._records.append({
                "light": "directional", "direction": [float(x) for x in d], "maps": 1,
                "half_width": half,
                "bias": {"texel": texel, "constant_texels": 1.0, "max_slope": _MAX_SLOPE,
                         "max": texel * (1.0 + self._reach() * _MAX_SLOPE)}})
        return self._maps[key]

    def _reach(self) -> float:
        """The farthest a compared texel centre lies from the projection, in texels."""
        return math.sqrt(2.0) * (self.pcf + 1) / 2.0

    # ------------------------------------------------------------------ lookups
    def _lookup(self, entry, points, normals):
        depth, frames, eye, cube, half = entry
        out = np.ones(len(points))
        if len(points):
            with threads_for(len(points) * self.pcf * self.pcf):
                _visible(depth, frames, eye, cube, half, points, normals, self.pcf,
                         _MAX_SLOPE, out)
        return out

    def point(self, position, points, normals, skip: int = -1) -> np.ndarray:
        """Visible fraction of a point light at each point.

        Parameters
        ----------
        position : (3,) float64
            The light (an area light's sub-light: one call per sub-light; the cube map is
            kept per position).
        points : (n, 3) float64
            Receivers on the scene's surfaces.
        normals : (n, 3) float64
            Their normals, facing the side that is lit (any length but zero).
        skip : int
            An object left out of the map (the lamp an area light's sub-lights lie on,
            which must not shadow them); -1 for none. Its maps are kept apart.

        Returns
        -------
        (n,) float64
            In [0, 1]; 1 where N.L <= 0.
        """
        points, normals = _check_points(points, normals, "shadow_map.point")
        position = np.asarray(position, np.float64).reshape(3)
        if self._box is None:
            return np.ones(len(points))
        entry = self._cube(position, skip)
        self._draw_faces(position, points, skip)
        return self._lookup(entry, points, normals)

    def directional(self, direction, points, normals) -> np.ndarray:
        """Visible fraction of a directional light at each point.

        Parameters
        ----------
        direction : (3,) float64
            The way the light travels (any length but zero).
        points, normals : (n, 3) float64
            As in :meth:`point`.

        Returns
        -------
        (n,) float64
            In [0, 1]; 1 where N.L <= 0 and outside the map (where nothing casts).
        """
        points, normals = _check_points(points, normals, "shadow_map.directional")
        direction = np.asarray(direction, np.float64).reshape(3)
        if not np.linalg.norm(direction) > TOL.zero_vector:
            raise RenderlabError("shadow_map.directional: the light's direction is zero; "
                                 "give the way the light travels")
        if self._box is None:
            return np.ones(len(points))
        return self._lookup(self._directional(direction), points, normals)

    @property
    def stats(self) -> dict:
        """For run.json: the maps rendered, their size, the bytes they hold, the filter and
        the bias of each light's maps."""
        return {"size": self.size, "pcf": self.pcf, "filter": _FILTER,
                "maps_rendered": sum(r["maps"] for r in self._records),
                "bytes": sum(entry[0].nbytes for entry in self._maps.values()),
                "bias_rule": _BIAS_RULE, "lights": [dict(r) for r in self._records]}


# no division can be by zero (each divisor is checked or a positive constant), so
# error_model="numpy" drops numba's per-division checks
@njit(cache=True, error_model="numpy")
def _fraction(depth, frames, eye, cube, half, p, n, pcf, max_slope):
    """Visible fraction at point ``p`` with normal ``n`` (see the module docstring)."""
    size = depth.shape[1]
    d0, d1, d2 = p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]
    face = 0
    if cube:
        a0, a1, a2 = abs(d0), abs(d1), abs(d2)
        if a0 >= a1 and a0 >= a2:
            face = 0 if d0 >= 0 else 1
        elif a1 >= a2:
            face = 2 if d1 >= 0 else 3
        else:
            face = 4 if d2 >= 0 else 5
    fr = frames[face]
    x = d0 * fr[0, 0] + d1 * fr[0, 1] + d2 * fr[0, 2]
    y = d0 * fr[1, 0] + d1 * fr[1, 1] + d2 * fr[1, 2]
    z = d0 * fr[2, 0] + d1 * fr[2, 1] + d2 * fr[2, 2]
    n_len = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    if not z > 0.0 or not n_len > 0.0:
        return 1.0
    nr = (n[0] * fr[0, 0] + n[1] * fr[0, 1] + n[2] * fr[0, 2]) / n_len
    nu = (n[0] * fr[1, 0] + n[1] * fr[1, 1] + n[2] * fr[1, 2]) / n_len
    nf = (n[0] * fr[2, 0] + n[1] * fr[2, 1] + n[2] * fr[2, 2]) / n_len
    if cube:
        xn, yn = x / (z * half), y / (z * half)
        n_dot_w = nr * x / z + nu * y / z + nf     # N.w, w = d / z: minus |w| N.L
        texel = 2.0 * z * half / size
    else:
        xn, yn = x / half, y / half
        n_dot_w = nf
        texel = 2.0 * half / size
    if not n_dot_w < 0.0:
        return 1.0
    slope = min(math.sqrt(nr * nr + nu * nu) / -n_dot_w, max_slope)
    sx = (xn + 1.0) * 0.5 * size
    sy = (1.0 - yn) * 0.5 * size
    if not cube and not (0.0 <= sx <= size and 0.0 <= sy <= size):
        return 1.0
    j0 = int(math.floor(sx - 0.5 * pcf + 0.5))
    i0 = int(math.floor(sy - 0.5 * pcf + 0.5))
    lit = 0
    for a in range(pcf):
        i = min(max(i0 + a, 0), size - 1)
        for b in range(pcf):
            j = min(max(j0 + b, 0), size - 1)
            reach = math.sqrt((j + 0.5 - sx) ** 2 + (i + 0.5 - sy) ** 2)
            if depth[face, i, j] >= z - texel * (1.0 + reach * slope):
                lit += 1
    return lit / (pcf * pcf)


@njit(cache=True, parallel=True, error_model="numpy")
def _visible(depth, frames, eye, cube, half, points, normals, pcf, max_slope, out):
    for k in prange(points.shape[0]):
        out[k] = _fraction(depth, frames, eye, cube, half, points[k], normals[k], pcf,
                           max_slope)


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
