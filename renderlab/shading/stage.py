"""The shading stage: every visibility method's FragmentBuffer to linear RGB.

One path for all of them. Each object is shaded by its own method (``objects[i].shading``
overrides ``render.shading``); where the buffer carries per-pixel fragment lists (the
A-buffer), the lists are walked front to back and composited
(:func:`renderlab.shading.composite.composite`), the same per-object shading lighting
every layer.
"""

from __future__ import annotations

import sys

import numpy as np

from renderlab.raster.fragments import FragmentBuffer
from renderlab.registry import SHADING
from renderlab.shading.composite import composite
from renderlab.shading.emission import add_emission

__all__ = ["shade"]


def _shade_by_object(fragments, geometry, camera, materials, lights, specular, face_method,
                     methods, options, stats):
    """Each method shades only the fragments of its own objects; the results add up.

    ``face_method`` (nf,) int16 is each face's index into ``methods``; ``options`` maps a
    method's name to its keyword options."""
    if len(methods) == 1:
        return SHADING[methods[0]](fragments, geometry, camera, materials, lights, specular,
                                   stats=stats, **options.get(methods[0], {}))
    rgb = np.zeros(fragments.prim.shape[:2] + (3,), np.float32)
    for k, method in enumerate(methods):
        mine = fragments.prim >= 0
        mine[mine] = face_method[fragments.prim[mine]] == k
        part = FragmentBuffer(prim=np.where(mine, fragments.prim, -1).astype(np.int32),
                              depth=fragments.depth, bary=fragments.bary,
                              offsets=fragments.offsets)
        counters: dict = {}
        rgb += SHADING[method](part, geometry, camera, materials, lights, specular,
                               stats=counters, **options.get(method, {}))
        stats[method] = counters
    return rgb


def _with_emission(shade_buffer):
    """``shade_buffer`` plus each covered sample's material emission (pixel means, as the
    shading methods return them)."""
    def shade_emitting(frags, geometry, camera, materials, lights, specular, *, stats):
        rgb = shade_buffer(frags, geometry, camera, materials, lights, specular, stats=stats)
        # over the shaded buffer when nothing but this frame holds it (getrefcount's
        # argument and the name rgb): the methods return a new array each call
        mine = sys.getrefcount(rgb) <= 2
        return add_emission(rgb, frags.prim, geometry.face_material, materials.emission,
                            in_place=mine)
    return shade_emitting


def shade(fragments, geometry, camera, materials, lights, specular, object_methods,
          stats=None, options=None, shadows=None):
    """Shade the visible fragments, compositing fragment lists where there are any.

    Parameters
    ----------
    fragments : FragmentBuffer
        From any visibility method; ``lists`` set by one that produces fragment lists.
    geometry : Geometry
    camera : CameraModel
    materials : MaterialTable
    lights : LightTable
    specular : {"phong", "blinn"}
    object_methods : sequence of str
        (n_objects,) the shading method of each object (``Geometry.object_names`` order).
    stats : dict, optional
        Receives the methods' counters (under each method's name when objects use several)
        and, for fragment lists, ``composite_layers`` and ``samples_composited``.
    options : dict, optional
        {method name: its options model (``render.<method>``)} for the shading methods that
        declare one; absent methods run with their defaults.
    shadows : renderlab.shadows.Shadows, optional
        The render's shadowed lights: each buffer (each fragment-list layer too) is
        shaded, then every light's hidden share is taken out
        (:mod:`renderlab.shadows.stage`). None: no shadows.

    Returns
    -------
    rgb : (H, W, 3) float32
        Linear RGB averaged over the samples, uncovered samples adding 0 (premultiplied).
    alpha : (H, W) float32 or None
        Opacity-weighted coverage from compositing fragment lists; None without lists
        (the coverage of ``fragments`` is then the alpha).
    """
    stats = {} if stats is None else stats
    options = {name: dict(model) for name, model in (options or {}).items()}
    methods = tuple(sorted(set(object_methods)))
    codes = np.array([methods.index(m) for m in object_methods], np.int16)
    face_method = codes[np.asarray(geometry.face_object, np.int64)]

    def shade_buffer(frags, geometry, camera, materials, lights, specular, *, stats):
        return _shade_by_object(frags, geometry, camera, materials, lights, specular,
                                face_method, methods, options, stats)

    if shadows is not None:
        shade_buffer = shadows.wrap(shade_buffer)
    if getattr(materials, "emission", None) is not None:
        # after the shadows: a surface's own light is never in shadow
        shade_buffer = _with_emission(shade_buffer)
    if fragments.lists is None:
        return shade_buffer(fragments, geometry, camera, materials, lights, specular,
                            stats=stats), None
    return composite(fragments, geometry, camera, materials, lights, specular, shade_buffer,
                     stats=stats)
