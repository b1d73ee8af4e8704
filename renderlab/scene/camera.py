"""The camera: look-at frame, projection and viewport, with Mitsuba's conventions.

View space is right-handed with the camera at the origin looking down -z (x right, y up),
as OpenGL's; ``depth`` everywhere in renderlab is the distance along the forward axis
(= -z_view), positive in front of the eye. Raster space has pixel (row i, column j)
centred at (j + 0.5, i + 0.5), row 0 at the top, as in Mitsuba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from renderlab.errors import RenderlabError

__all__ = ["CameraModel", "camera_from_config", "bounding_sphere", "fit_camera",
           "fit_to_geometry", "FIT_MARGIN"]

#: ``camera.fit`` frames the bounding sphere with this much room: the sphere's radius
#: times FIT_MARGIN fills the narrower half field of view.
FIT_MARGIN = 1.1


@dataclass(frozen=True)
class CameraModel:
    """A resolved camera.

    Attributes
    ----------
    kind : {"perspective", "orthographic"}
    eye, forward, right, up : (3,) float64
        Camera position and its orthonormal frame (right = forward x up_hint).
    width, height : int
        Image size in pixels.
    half_width, half_height : float
        Perspective: tangents of the half field of view; orthographic: half the view's
        world-space extent.
    near, far : float
        Clip distances along ``forward``.
    """

    kind: str
    eye: np.ndarray
    forward: np.ndarray
    right: np.ndarray
    up: np.ndarray
    width: int
    height: int
    half_width: float
    half_height: float
    near: float
    far: float

    @property
    def perspective(self) -> bool:
        return self.kind == "perspective"

    def view_matrix(self) -> np.ndarray:
        """(4, 4) float64: world to view space (camera at origin, looking down -z)."""
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = self.right, self.up, -self.forward
        m[:3, 3] = -m[:3, :3] @ self.eye
        return m

    def projection_matrix(self) -> np.ndarray:
        """(4, 4) float64: view to clip space; NDC in [-1, 1]^3, near plane at z_ndc = -1."""
        n, f = self.near, self.far
        p = np.zeros((4, 4))
        if self.perspective:
            p[0, 0] = 1.0 / self.half_width
            p[1, 1] = 1.0 / self.half_height
            p[2, 2] = -(f + n) / (f - n)
            p[2, 3] = -2.0 * f * n / (f - n)
            p[3, 2] = -1.0
        else:
            p[0, 0] = 1.0 / self.half_width
            p[1, 1] = 1.0 / self.half_height
            p[2, 2] = -2.0 / (f - n)
            p[2, 3] = -(f + n) / (f - n)
            p[3, 3] = 1.0
        return p

    def clip_matrix(self) -> np.ndarray:
        """(4, 4) float64: world to clip space."""
        return self.projection_matrix() @ self.view_matrix()

    def ndc_to_raster(self, ndc_xy: np.ndarray) -> np.ndarray:
        """(n, 2) NDC x, y to (n, 2) raster x (columns), y (rows, down)."""
        ndc_xy = np.asarray(ndc_xy, np.float64)
        x = (ndc_xy[..., 0] + 1.0) * 0.5 * self.width
        y = (1.0 - ndc_xy[..., 1]) * 0.5 * self.height
        return np.stack([x, y], axis=-1)

    def to_raster(self, points: np.ndarray) -> np.ndarray:
        """Project world points.

        Parameters
        ----------
        points : (n, 3) float
            World-space positions (in front of the eye for perspective cameras).

        Returns
        -------
        (n, 3) float64
            Raster x (column), raster y (row, downwards), depth along ``forward``.
        """
        p = np.asarray(points, np.float64) - self.eye
        depth = p @ self.forward
        xv, yv = p @ self.right, p @ self.up
        if self.perspective:
            with np.errstate(divide="ignore", invalid="ignore"):
                xn, yn = xv / (depth * self.half_width), yv / (depth * self.half_height)
        else:
            xn, yn = xv / self.half_width, yv / self.half_height
        xy = self.ndc_to_raster(np.stack([xn, yn], axis=-1))
        return np.concatenate([xy, depth[:, None]], axis=1)

    def view_vectors(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) float64: the course's view vector V from the eye to each point.

        Orthographic cameras have one view direction, ``forward``, for every point.
        """
        points = np.asarray(points, np.float64)
        if self.perspective:
            return points - self.eye
        return np.broadcast_to(self.forward, points.shape).copy()


def _normalize(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def bounding_sphere(points) -> tuple[np.ndarray, float]:
    """A sphere around ``points`` ((n, 3)): the centre of their bounding box, and the
    largest distance from it (not the minimal sphere, but deterministic and within
    sqrt(3) of it); radius 1 for a single point, so a camera can still frame it."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    if not len(p):
        raise RenderlabError("camera.fit: there is nothing to frame (no vertices)")
    centre = (p.min(axis=0) + p.max(axis=0)) / 2.0
    radius = float(np.sqrt(((p - centre) ** 2).sum(axis=1).max()))
    return centre, (radius if radius > 0 else 1.0)


def fit_camera(cam, centre, radius: float, width: int, height: int,
               margin: float = FIT_MARGIN):
    """``cam`` (a validated ``scene.camera``) moved to frame a sphere.

    The view direction (origin -> target) and the field of view are kept; the target
    becomes ``centre`` and the origin moves along the same direction to the distance
    ``radius * margin / sin(a)``, ``a`` the narrower half field of view (the image's
    aspect decides which), so the sphere fits both ways. An orthographic camera keeps
    its distance rule (``2 radius margin`` from the centre) and gets the ``height`` that
    fits. ``near`` and ``far`` not given in the scene become half the distance to the
    sphere and twice the distance past it.

    Returns
    -------
    the camera model's type (a copy; ``fit`` is kept, so fitting again is the same)
    """
    c = np.asarray(centre, np.float64)
    d = _normalize(np.subtract(cam.target, cam.origin))
    r = float(radius) * margin
    aspect = width / height
    if cam.type == "perspective":
        t = math.tan(math.radians(cam.fov) / 2.0)
        tx, ty = (t, t / aspect) if cam.fov_axis == "x" else (t * aspect, t)
        distance = r / math.sin(math.atan(min(tx, ty)))
        update = {}
    else:
        distance = 2.0 * r
        update = {"height": 2.0 * r * max(1.0, 1.0 / aspect)}
    origin = c - d * distance
    fields = cam.model_fields_set
    if "near" not in fields:
        update["near"] = float((distance - r) * 0.5)
    if "far" not in fields:
        update["far"] = float(max((distance + r) * 2.0, update.get("near", cam.near) * 2.0))
    update.update(origin=tuple(float(x) for x in origin), target=tuple(float(x) for x in c))
    return cam.model_copy(update=update)


def fit_to_geometry(cam, geometry, width: int, height: int):
    """``cam`` fitted (:func:`fit_camera`) to the bounding sphere of the objects
    ``cam.fit`` names (``True``: all of them), or ``cam`` itself when ``fit`` is off.

    Returns
    -------
    camera : the camera model's type
    sphere : (centre (3,) ndarray, radius float) or None
    """
    fit = getattr(cam, "fit", False)
    if not fit:
        return cam, None
    faces = np.asarray(geometry.faces)
    if fit is not True:
        names = list(geometry.object_names)
        ids = [names.index(n) for n in fit if n in names]
        faces = faces[np.isin(np.asarray(geometry.face_object), ids)]
    if not len(faces):
        what = "the objects" if fit is True else f"{', '.join(fit)}"
        raise RenderlabError(f"camera.fit: {what} have no triangles to frame; list objects "
                             f"that are visible, or set camera.fit: false")
    centre, radius = bounding_sphere(np.asarray(geometry.vertices)[np.unique(faces)])
    return fit_camera(cam, centre, radius, width, height), (centre, radius)


def camera_from_config(cam, width: int, height: int, geometry=None) -> CameraModel:
    """Build a :class:`CameraModel` from a validated ``scene.camera`` and the image size.

    ``geometry`` (the scene's :class:`~renderlab.scene.geometry.Geometry`) is needed when
    ``cam.fit`` is set: the camera is then fitted to it first (:func:`fit_to_geometry`).
    """
    if getattr(cam, "fit", False):
        if geometry is None:
            raise RenderlabError("camera.fit: the camera is fitted to the geometry; build it "
                                 "first and pass camera_from_config(cam, w, h, geometry)")
        cam = fit_to_geometry(cam, geometry, width, height)[0]
    eye = np.asarray(cam.origin, np.float64)
    with np.errstate(all="ignore"):
        forward = _normalize(np.subtract(cam.target, cam.origin))
        right = _normalize(np.cross(forward, cam.up))
        up = np.cross(right, forward)
    # the loader bounds every coordinate; only a Scene built around it can fail here
    if not (np.isfinite(forward).all() and np.isfinite(right).all()):
        raise RenderlabError("camera: origin, target and up give no finite view frame (is a "
                             "coordinate beyond the scene format's +-1e15?)")
    aspect = width / height
    if cam.type == "perspective":
        t = math.tan(math.radians(cam.fov) / 2.0)
        if cam.fov_axis == "x":
            hw, hh = t, t / aspect
        else:
            hw, hh = t * aspect, t
    else:
        hh = cam.height / 2.0
        hw = hh * aspect
    return CameraModel(kind=cam.type, eye=eye, forward=forward, right=right, up=up,
                       width=width, height=height, half_width=hw, half_height=hh,
                       near=float(cam.near), far=float(cam.far))
