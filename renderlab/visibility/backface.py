"""Back-face detection: the course's object-space sign test on V.N (section 5.1.1).

The test
--------
For a face with normal N and the view vector V from the eye to any vertex of the face
(the "projector" P -> A of the course; for an orthographic camera the single view
direction ``forward``)::

    V.N < 0   front face (visible)
    V.N > 0   back face (removed)
    V.N = 0   edge-on, "on the line of view" (kept: it covers no area anyway)

Any vertex gives the same V.N for a planar face, since (A - B).N = 0 for two of its
vertices A, B. ``|V.N| <= TOL.edge_on * |V| |N|`` counts as zero.

Mapping from the course's convention
------------------------------------
The course numbers a polygon's vertices **clockwise** as seen by the viewer in a
**left-handed** view space and takes ``N = (V2 - V1) x (V3 - V2)``. renderlab numbers front
faces **counter-clockwise** as seen by the viewer in a **right-handed** world space and takes
``N`` by the right-hand rule (``Geometry.face_normals``). Going from one handedness to the
other is a mirror (e.g. z -> -z): it turns the apparent clockwise order into
counter-clockwise and also flips the sense of the cross product; the two flips cancel, so
both conventions give the same outward normal N, and the same sign test applies unchanged.
(The course's face AED with A(1,0,0), E(0,1,0), D(0,0,1) is renderlab's face [A, E, D]:
N = AE x AD = (1, 1, 1), outward from the origin.)
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for
from renderlab.tolerances import TOL

__all__ = ["front_facing", "classify", "view_dot_normal"]


def classify(normal, view) -> str:
    """The course's verdict for one face.

    Parameters
    ----------
    normal : (3,) float
        Face normal N (outward, any length).
    view : (3,) float
        View vector V from the eye to a vertex of the face (or the view direction).

    Returns
    -------
    {'front', 'back', 'edge-on'}
        ``V.N < 0`` front, ``V.N > 0`` back, otherwise (within ``TOL.edge_on``) edge-on.

    Examples
    --------
    >>> classify((1, 1, 1), (-4, -5, -5))      # face AED seen from P(5, 5, 5): V.N = -14
    'front'
    >>> classify((-3, 1, -2), (-1, 0, -1))     # n2.v = 5
    'back'
    """
    n = np.asarray(normal, np.float64)
    v = np.asarray(view, np.float64)
    d = float(n @ v)
    eps = TOL.edge_on * float(np.linalg.norm(n) * np.linalg.norm(v))
    if d < -eps:
        return "front"
    if d > eps:
        return "back"
    return "edge-on"


@njit(cache=True)
def _dot_and_norms(vertices, faces, normals, eye, forward, perspective, f):
    """V.N and |V| |N| of face ``f``: V from the eye to its first corner (perspective) or
    the view direction (orthographic)."""
    if perspective:
        a = faces[f, 0]
        vx = vertices[a, 0] - eye[0]
        vy = vertices[a, 1] - eye[1]
        vz = vertices[a, 2] - eye[2]
    else:
        vx, vy, vz = forward[0], forward[1], forward[2]
    nx, ny, nz = normals[f, 0], normals[f, 1], normals[f, 2]
    return (vx * nx + vy * ny + vz * nz,
            np.sqrt((vx * vx + vy * vy + vz * vz) * (nx * nx + ny * ny + nz * nz)))


@njit(cache=True, parallel=True)
def _vdotn(vertices, faces, normals, eye, forward, perspective, out):
    for f in prange(faces.shape[0]):
        out[f, 0], out[f, 1] = _dot_and_norms(vertices, faces, normals, eye, forward,
                                              perspective, f)


@njit(cache=True, parallel=True)
def _front(vertices, faces, normals, eye, forward, perspective, edge_on, out):
    """``out[f] = not (V.N > edge_on * |V| |N|)``: :func:`_vdotn` and the test in one pass."""
    for f in prange(faces.shape[0]):
        d, s = _dot_and_norms(vertices, faces, normals, eye, forward, perspective, f)
        out[f] = not (d > edge_on * s)


def _inputs(geometry, camera):
    return (np.ascontiguousarray(geometry.vertices, np.float64),
            np.ascontiguousarray(geometry.faces, np.int32),
            np.ascontiguousarray(geometry.face_normals, np.float64),
            np.ascontiguousarray(camera.eye, np.float64),
            np.ascontiguousarray(camera.forward, np.float64),
            bool(camera.perspective))


def view_dot_normal(geometry, camera) -> np.ndarray:
    """V.N and |V||N| per face.

    Parameters
    ----------
    geometry : Geometry
    camera : CameraModel

    Returns
    -------
    (nf, 2) float64
        Column 0: V.N with V from the eye to the face's first vertex (perspective) or
        ``forward`` (orthographic); column 1: |V| |N|.
    """
    args = _inputs(geometry, camera)
    out = np.empty((len(args[1]), 2))
    if len(out):
        with threads_for(len(out)):
            _vdotn(*args, out)
    return out


def front_facing(geometry, camera) -> np.ndarray:
    """Which faces survive back-face detection.

    Parameters
    ----------
    geometry : Geometry
        ``vertices`` (nv, 3), ``faces`` (nf, 3) counter-clockwise from the front,
        ``face_normals`` (nf, 3) (zero for degenerate faces, which are kept).
    camera : CameraModel

    Returns
    -------
    (nf,) bool
        True for front-facing and edge-on faces (V.N <= 0 within ``TOL.edge_on``), False
        for back faces (V.N > 0).
    """
    args = _inputs(geometry, camera)
    out = np.empty(len(args[1]), np.bool_)
    if len(out):
        with threads_for(len(out)):
            _front(*args, float(TOL.edge_on), out)
    return out


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
