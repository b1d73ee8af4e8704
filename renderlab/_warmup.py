"""Compile every numba kernel once, so that later processes only load them from the cache.

``make venv`` (and so ``make render`` and ``make test``) runs ``python -m renderlab._warmup``
once after installing: it renders a tiny scene (16x12 pixels: a sphere, a cube, a
transparent quad, point, directional, area and ambient light) through every registered
visibility method x every shading method, with 1 and 4 samples per pixel, with and without
transparency (A-buffer), with depth cueing, with shadow rays, shadow maps, ambient
occlusion and emission, and writes PNG, EXR and CMYK TIFF, then calls
the few kernels such a scene never reaches (chosen by mesh size) through the functions that
choose them, so every kernel is compiled for the argument types real renders pass it and
its machine code lands in numba's cache (``cache=True``: ``__pycache__`` beside each module,
or ``NUMBA_CACHE_DIR`` when set; keyed on the sources each module imports, see
``renderlab/_jit.py``).

Exits 1 with a one-line message when any render fails.
"""

from __future__ import annotations

import sys
import tempfile
import time

__all__ = ["tiny_scene", "main"]


def tiny_scene(visibility="zbuffer", shading="phong", samples=1, *, transparent=False,
               depth_cue=False, outputs=None, width=16, height=12, shadows="none",
               occlusion=False, emission=False) -> dict:
    """The warm-up's scene as a dict for :func:`renderlab.config.loader.scene_from_dict`."""
    objects = [
        {"name": "ball", "shape": {"type": "sphere", "subdivisions": 1}, "material": "red",
         "smooth": True, "transform": {"scale": 0.6, "translate": [-0.5, 0.6, 0]}},
        {"name": "box", "shape": {"type": "cube"}, "material": "blue",
         "transform": {"scale": 0.4, "rotate": {"axis": [0, 1, 0], "angle": 30},
                       "translate": [0.7, 0.4, 0]}},
        {"name": "floor", "shape": {"type": "plane", "size": [4, 4]}, "material": "floor"},
    ]
    if transparent:
        objects.append({"name": "glass", "shape": {"type": "plane", "size": [1.5, 1.5]},
                        "material": "glass",
                        "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90},
                                      "translate": [0, 0.6, 1.0]}})
    render = {"visibility": visibility, "shading": shading, "samples": samples}
    if depth_cue:
        render["depth_cue"] = {"near": 3, "far": 9, "min": 0.2, "max": 1.0}
    if shadows != "none":
        render["shadows"] = shadows
        render["shadow_map"] = {"size": 64, "pcf": 3}
    if occlusion:
        render["ambient_occlusion"] = {"rays": 4}
    data = {
        "image": {"width": width, "height": height, "background": [0.1, 0.1, 0.15]},
        "camera": {"type": "perspective", "origin": [0, 2, 5], "target": [0, 0.4, 0],
                   "fov": 40},
        "materials": {
            "red": {"kd": [0.8, 0.2, 0.1], "ks": 0.3, "shininess": 30},
            "blue": {"kd": [0.1, 0.2, 0.8]},
            "floor": {"kd": 0.6},
            "glass": {"kd": [0.3, 0.8, 0.4], "opacity": 0.5},
        },
        "objects": objects,
        "lights": [
            {"type": "ambient", "intensity": 0.2},
            {"type": "point", "position": [2, 3, 2], "intensity": 6,
             "attenuation": [1, 0, 0.5]},
            {"type": "directional", "direction": [-0.5, -1, -0.6], "intensity": 0.7},
            {"type": "area", "center": [0, 2.5, 0], "u": [1, 0, 0], "v": [0, 0, 0.5],
             "radiance": [4, 4, 4], "samples": 4},
        ],
        "render": render,
    }
    if outputs is not None:
        data["output"] = outputs
    if emission:
        data["materials"]["blue"]["emission"] = [0.5, 0.5, 1.0]
    return data


# A unit cube whose sides' two triangles are six faces apart (the first of each side, then
# the second), as a mesh file may order them.
_BOX_OBJ = """\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3
f 5 6 7
f 1 2 6
f 4 8 7
f 1 5 8
f 2 3 7
f 1 3 2
f 5 7 8
f 1 6 5
f 4 7 3
f 1 8 4
f 2 7 6
"""


def _cases():
    from renderlab.registry import SHADING, VISIBILITY

    for vis in VISIBILITY.names():
        for sh in SHADING.names():
            for samples in (1, 4):
                yield f"{vis} x {sh}, samples {samples}", dict(
                    visibility=vis, shading=sh, samples=samples)
    for sh in SHADING.names():
        for samples in (1, 4):
            yield f"abuffer x {sh}, transparent, samples {samples}", dict(
                visibility="abuffer", shading=sh, samples=samples, transparent=True)
    yield "zbuffer x phong, depth cue", dict(depth_cue=True)
    for mode in ("ray", "shadow_map"):
        for samples in (1, 4):
            yield f"zbuffer x phong, {mode} shadows, ambient occlusion, samples {samples}", \
                dict(shadows=mode, occlusion=True, emission=True, samples=samples)
        yield f"abuffer x phong, transparent, {mode} shadows", dict(
            visibility="abuffer", transparent=True, shadows=mode, samples=4)
    yield "abuffer x phong, transparent, depth cue", dict(
        visibility="abuffer", transparent=True, depth_cue=True)


def main(argv=None) -> int:
    print("renderlab: compiling the numba kernels once (numba's cache; "
          "about two minutes)...", flush=True)
    t0 = time.perf_counter()
    label = "import renderlab"
    try:
        from renderlab.config.loader import scene_from_dict
        from renderlab.io.outputs import write_outputs
        from renderlab.pipeline import render

        n = 0
        for label, kw in _cases():
            render(scene_from_dict(tiny_scene(**kw)))
            n += 1
        label = "outputs (png, exr, tiff_cmyk)"
        result = render(scene_from_dict(tiny_scene(outputs={
            "formats": ["png", "exr", "tiff_cmyk"], "color_model": "cmyk"})))
        with tempfile.TemporaryDirectory(prefix="renderlab-warmup-") as tmp:
            write_outputs(result, tmp)
        n += 1
        label = "metrics"
        import renderlab.metrics  # noqa: F401  (no numba kernels today; import only)
        label = "shape builders"  # compiled builders the tiny scene does not use
        from renderlab.scene.build import build_geometry
        from renderlab.scene.shapes import uv_sphere

        uv_sphere(3, 4)
        balls = tiny_scene()      # the UV sphere's merged mesh: the kernels on int32 faces
        balls["objects"] = [{"shape": {"type": "uv_sphere", "stacks": 3, "slices": 4},
                             "material": "red", "smooth": smooth} for smooth in (True, False)]
        build_geometry(scene_from_dict(balls))
        label = "split of corners against their face"   # only meshes wound both ways
        import numpy as np

        from renderlab.scene.normals import split_against_face, vertex_normals

        sheet_v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
        sheet_f = np.array([[0, 1, 2], [0, 2, 1]])
        split_against_face(sheet_v, sheet_f, vertex_normals(sheet_v, sheet_f))
        label = "fragments from ids, both set-ups"   # chosen by triangles per sample
        from renderlab.raster.triangles import _warm_kernels

        _warm_kernels()
        label = "depth sort tie groups"   # only coplanar overlapping faces reach them
        decal = tiny_scene("depth_sort")
        decal["objects"].append({"name": "decal", "shape": {"type": "plane", "size": [2, 2]},
                                 "material": "blue",
                                 "transform": {"rotate": {"axis": [0, 1, 0], "angle": 30}}})
        render(scene_from_dict(decal))
        label = "a mesh file's polygons"   # coplanar faces out of face order: mesh files
        import os

        from renderlab.scene.build import build_geometry_report

        with tempfile.TemporaryDirectory(prefix="renderlab-warmup-") as tmp:
            with open(os.path.join(tmp, "box.obj"), "w") as fh:
                fh.write(_BOX_OBJ)
            boxed = tiny_scene()
            boxed["objects"] = [{"shape": {"type": "mesh", "path": "box.obj"},
                                 "material": "red"}]
            build_geometry_report(scene_from_dict(boxed), tmp, cache=False)
        label = "near-plane clipping"   # only faces that cross the near plane are clipped
        from renderlab.registry import VISIBILITY

        for vis in VISIBILITY.names():
            low = tiny_scene(vis)
            low["camera"].update(origin=[0, 0.3, 1.2], target=[0, 0.3, -2])
            render(scene_from_dict(low))
    except BaseException as exc:  # noqa: BLE001  one clear line, never silent
        if isinstance(exc, KeyboardInterrupt):
            raise
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        print(f"renderlab: warm-up failed at {label}: {type(exc).__name__}: {msg}",
              file=sys.stderr, flush=True)
        return 1
    print(f"renderlab: {n} warm-up renders done, numba kernels compiled and cached in "
          f"{time.perf_counter() - t0:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
