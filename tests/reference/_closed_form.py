"""Closed-form predictions at pixel centres, in float64, from CameraModel alone."""

from __future__ import annotations

import numpy as np


def pixel_rays(camera):
    """Origins and unit directions (H, W, 3) of the pixel-centre rays of ``camera``."""
    j = (np.arange(camera.width) + 0.5) / camera.width * 2 - 1
    i = 1 - (np.arange(camera.height) + 0.5) / camera.height * 2
    x, y = np.meshgrid(j * camera.half_width, i * camera.half_height)
    x, y = x[..., None], y[..., None]
    if camera.perspective:
        d = camera.forward + x * camera.right + y * camera.up
        o = np.broadcast_to(camera.eye, d.shape)
    else:
        o = camera.eye + x * camera.right + y * camera.up
        d = np.broadcast_to(camera.forward, o.shape)
    return o, d / np.linalg.norm(d, axis=-1, keepdims=True)


def plane_hits(camera, point, normal, half=None, center=None, axes=None):
    """Hit points (H, W, 3) and mask (H, W) of pixel-centre rays with the plane (point, normal).

    ``half``/``center``/``axes``: optionally limit to the rectangle center + a*axes[0] +
    b*axes[1], |a|, |b| <= half (axes unit).
    """
    o, d = pixel_rays(camera)
    n = np.asarray(normal, float)
    t = ((np.asarray(point, float) - o) @ n) / (d @ n)
    p = o + t[..., None] * d
    mask = t > 0
    if half is not None:
        rel = p - np.asarray(center, float)
        for ax in axes:
            mask &= np.abs(rel @ np.asarray(ax, float)) <= half
    return p, mask


def textbook(p, n, eye_or_forward, kd, ks, shin, lights, perspective=True, specular="phong",
             ia=(0, 0, 0), ka=(0, 0, 0), geo_normal=None):
    """I = Ia Ka + sum fatt IL (kd N.L + ks spec) for points p (..., 3), shading normal n
    ((3,) or (..., 3)); the two-sided flip is decided by ``geo_normal`` (default n).

    ``lights``: dicts as in the scene format (point with attenuation, directional).
    """
    n = np.broadcast_to(np.asarray(n, float), p.shape)
    geo_n = n if geo_normal is None else np.broadcast_to(np.asarray(geo_normal, float), p.shape)
    if perspective:
        v = np.asarray(eye_or_forward, float) - p
    else:
        v = -np.broadcast_to(np.asarray(eye_or_forward, float), p.shape)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    n = np.where(np.sum(geo_n * v, -1, keepdims=True) < 0, -n, n)  # two-sided, per face
    out = np.zeros(p.shape) + np.asarray(ia, float) * np.asarray(ka, float)
    for light in lights:
        if light["type"] == "point":
            lv = np.asarray(light["position"], float) - p
            d = np.linalg.norm(lv, axis=-1, keepdims=True)
            l = lv / d
            a0, a1, a2 = light.get("attenuation", (0, 0, 1))
            fatt = 1.0 / (a0 + a1 * d + a2 * d * d)
        else:
            dd = np.asarray(light["direction"], float)
            l = np.broadcast_to(-dd / np.linalg.norm(dd), p.shape)
            fatt = 1.0
        ndl = np.sum(n * l, -1, keepdims=True)
        if specular == "phong":
            x = np.sum((2 * ndl * n - l) * v, -1, keepdims=True)
        else:
            h = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
            x = np.sum(n * h, -1, keepdims=True)
        # max(x, 0)^n with 0^0 = 1: shininess 0 gives spec = 1 wherever N.L > 0
        spec = np.where((ndl > 0) & ((x > 0) | (shin == 0)), np.maximum(x, 0) ** shin, 0.0)
        il = np.asarray(light["intensity"], float)
        out = out + fatt * il * (np.asarray(kd, float) * np.maximum(ndl, 0)
                                 + np.asarray(ks, float) * spec)
    return out
