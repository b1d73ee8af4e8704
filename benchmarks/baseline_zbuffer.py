"""A plain numba z-buffer, the baseline the frame-time benchmark reports ratios to.

Deliberately simple (the "110-line numba z-buffer" of the architecture page): project,
bounding box, three edge functions per pixel, depth test, one thread. No clipping, no
fill rule, no shading: a floor for what a rasterizer costs on this machine.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _raster(xy, z, faces, width, height, depth, prim):
    for f in range(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        ax, ay, bx, by, cx, cy = xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]
        area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        if area <= 0.0:
            continue
        x0 = max(int(np.floor(min(ax, bx, cx))), 0)
        x1 = min(int(np.ceil(max(ax, bx, cx))), width - 1)
        y0 = max(int(np.floor(min(ay, by, cy))), 0)
        y1 = min(int(np.ceil(max(ay, by, cy))), height - 1)
        for i in range(y0, y1 + 1):
            py = i + 0.5
            for j in range(x0, x1 + 1):
                px = j + 0.5
                w0 = (cx - bx) * (py - by) - (cy - by) * (px - bx)
                w1 = (ax - cx) * (py - cy) - (ay - cy) * (px - cx)
                w2 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
                if w0 < 0.0 or w1 < 0.0 or w2 < 0.0:
                    continue
                d = (w0 * z[a] + w1 * z[b] + w2 * z[c]) / area
                if d < depth[i, j]:
                    depth[i, j] = d
                    prim[i, j] = f


def baseline_depth(vertices: np.ndarray, faces: np.ndarray, camera) -> np.ndarray:
    """(H, W) int32 visible face ids by the plain z-buffer (front faces only, y-down raster)."""
    r = camera.to_raster(vertices)
    depth = np.full((camera.height, camera.width), np.inf)
    prim = np.full((camera.height, camera.width), -1, np.int32)
    # raster y points down, so counter-clockwise front faces have negative area here:
    # swap two corners to keep the test a plain "all edge functions >= 0".
    _raster(r[:, :2].copy(), r[:, 2].copy(), faces[:, [0, 2, 1]].copy(), camera.width,
            camera.height, depth, prim)
    return prim
