"""One benchmark case in a fresh process: ``python -m benchmarks.bench_child '<case json>'``.

Prints one line ``@@{json}`` on stdout. The case (built by ``benchmarks/frame_time.py``)::

    {"scene": "sphere-20k", "visibility": "zbuffer", "shading": "phong",
     "width": 1024, "height": 1024, "triangles": null, "rounds": 3,
     "llvmpipe": false, "slow_s": 8.0}

What it measures, in this order:

1. ``rss_import_mb``: peak RSS after ``import renderlab`` and building the Scene.
2. A first ``renderlab.render`` (loads the cached kernels, builds the geometry):
   ``first_s``; then ``rss_peak_mb``: the process's peak RSS after that render (geometry,
   frame buffers and every temporary of one render; Linux's VmHWM, see :func:`_rss_mb`),
   taken before llvmpipe is opened so that its buffers are not counted.
3. ``rounds`` more renders (1 when the first took over ``slow_s``), each followed by
   three llvmpipe frames into each colour target when ``llvmpipe`` (RGBA8 and RGBA32F, a
   shader made for the scene: ``benchmarks/llvmpipe.py``; interleaved, so both see the
   same machine load; ``llvmpipe_targets`` per target, ``llvmpipe_ms`` the faster's),
   timed by :func:`renderlab.timing.measure` as every renderlab figure is: medians (and
   min-max, ``*_range``) of the whole call (``whole_ms``), of each pipeline stage
   (``stages_ms``), and of the stages after the geometry build (``render_ms``).
4. When the plan runs another method than asked (the A-buffer without transparency runs
   the depth buffer), the asked method's own visibility call is timed too
   (``direct_visibility_ms``), on the same geometry, camera and back-face mask.

Byte counts beside the RSS: ``mesh_bytes`` (every array of the Geometry) and
``frame_bytes`` (the FragmentBuffer and the Result's image, alpha, depth and object id).

A case with ``"probe": "memory"`` measures instead what one render needs over the running
renderlab (:func:`memory_probe`): a tiny scene of the same kind first loads every kernel,
then the peak RSS is reset (Linux ``/proc/self/clear_refs``) and the scene rendered once.
"""

from __future__ import annotations

import json
import resource
import statistics
import sys
import time


def _rss_mb() -> float:
    """Peak RSS of this process so far, MB: Linux's VmHWM, which starts afresh at exec
    (``ru_maxrss`` keeps the forking parent's peak across exec, so a child of a big
    process, pytest say, would report the parent's); ``ru_maxrss`` where there is no
    /proc."""
    hwm, = _status_mb("VmHWM")
    if hwm is not None:
        return hwm
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _nbytes(obj, names) -> int:
    """Bytes of the named arrays, an array that shares memory with one already counted
    (the geometry's face and polygon normals can be one array) counted once."""
    import numpy as np

    total, seen = 0, []
    for n in names:
        a = getattr(obj, n, None)
        if isinstance(a, np.ndarray) and not any(np.shares_memory(a, b) for b in seen):
            seen.append(a)
            total += a.nbytes
    return total


def _front_mask(result):
    """The back-face mask the pipeline used for ``result`` (None when nothing is culled)."""
    import numpy as np

    from renderlab.culling import cull_objects
    from renderlab.visibility.backface import front_facing

    scene, geometry, camera = result.scene, result.geometry, result.camera
    culled = cull_objects(geometry, camera.eye, result.plan.culling, camera,
                          np.array([scene.materials[o.material].opacity < 1
                                    for o in scene.objects]))
    if not culled.any():
        return None
    return front_facing(geometry, camera) | ~culled[geometry.face_object]


def run(case: dict) -> dict:
    import dataclasses

    import numpy as np

    import renderlab
    from benchmarks.bench_scenes import build
    from renderlab.registry import VISIBILITY

    scene = build(case["scene"], width=case["width"], height=case["height"],
                  visibility=case["visibility"], shading=case["shading"],
                  triangles=case.get("triangles"))
    out = {"rss_import_mb": _rss_mb()}
    t0 = time.perf_counter()
    result = renderlab.render(scene)
    out["first_s"] = time.perf_counter() - t0
    out["rss_peak_mb"] = _rss_mb()
    geo = result.geometry
    out["faces"] = int(result.stats["faces"])
    out["faces_culled"] = int(result.stats.get("faces_culled", 0))
    out["visibility_run"] = result.plan.visibility_run
    out["mesh_bytes"] = _nbytes(geo, [f.name for f in dataclasses.fields(geo)])
    out["frame_bytes"] = (_nbytes(result.fragments, ("prim", "depth", "bary"))
                          + _nbytes(result, ("image", "alpha", "depth", "object_id")))
    memory = getattr(result.plan, "memory", None)
    if memory is not None and hasattr(memory, "as_dict"):
        out["plan_memory"] = memory.as_dict()
    out["covered"] = int(np.count_nonzero(result.object_id >= 0))
    out["lit_samples"] = int(np.count_nonzero(result.fragments.prim >= 0))
    from renderlab.scene.lights import light_table

    lights = light_table(scene.lights)           # an area light: its sub-lights
    out["lights"] = lights.n_point + lights.n_directional
    rounds = 1 if out["first_s"] > case.get("slow_s", 8.0) else int(case["rounds"])
    out["rounds"] = rounds

    gl = None
    if case.get("llvmpipe"):
        from benchmarks.llvmpipe import LlvmpipeUnavailable, open_llvmpipe
        from renderlab.scene.lights import light_table, material_table

        try:
            gl = open_llvmpipe(geo, result.camera,
                               material_table(scene.materials, geo.material_names),
                               light_table(scene.lights))
            for target in gl.values():
                for _ in range(4):      # the first compiles the shader; then 3 untimed
                    target.time_frame()
            out["llvmpipe_renderer"] = next(iter(gl.values())).renderer
        except LlvmpipeUnavailable as e:
            out["llvmpipe_unavailable"] = str(e)

    from renderlab.timing import measure

    stages = {}
    gl_frames = {t: [] for t in gl} if gl is not None else {}

    def gl_round():
        for t, target in gl.items():        # every target between two renders
            for _ in range(_GL_FRAMES_PER_ROUND):
                gl_frames[t].append(target.time_frame())

    def one_render():
        r = renderlab.render(scene)
        for k, v in r.timings.items():
            stages.setdefault(k, []).append(v)
        return r

    result, whole, _ = measure(one_render, repeat=rounds, warmup=0,
                               between=gl_round if gl is not None else None)
    med = {k: 1e3 * statistics.median(v) for k, v in stages.items()}
    out["whole_ms"] = 1e3 * whole.median
    out["whole_ms_range"] = [1e3 * whole.min, 1e3 * whole.max]
    out["stages_ms"] = med
    after_geometry = [sum(v[i] for k, v in stages.items() if k != "geometry")
                      for i in range(rounds)]
    out["render_ms"] = 1e3 * statistics.median(after_geometry)
    out["render_ms_range"] = [1e3 * min(after_geometry), 1e3 * max(after_geometry)]
    if gl is not None:
        from benchmarks.llvmpipe import release_all

        by = {t: {"ms": 1e3 * statistics.median(f), "range": [1e3 * min(f), 1e3 * max(f)],
                  "frames": len(f)} for t, f in gl_frames.items()}
        best = min(by, key=lambda t: by[t]["ms"])   # every ratio is to the faster target
        out["llvmpipe_targets"] = by
        out["llvmpipe_target"] = best
        out["llvmpipe_ms"] = by[best]["ms"]
        out["llvmpipe_ms_range"] = by[best]["range"]
        out["llvmpipe_covered"] = gl[best].covered_pixels()
        release_all(gl)

    asked = case["visibility"]
    if result.plan.visibility_run != asked:
        meth = VISIBILITY[asked]
        mask = _front_mask(result)
        kw = ({"opacity": np.ones(geo.n_faces)} if "face_opacity" in meth.needs else {})
        _, direct, _ = measure(lambda: meth(geo, result.camera, mask, result.plan.samples,
                                            **kw), repeat=max(1, rounds), warmup=0)
        out["direct_visibility_ms"] = 1e3 * direct.median
    out["rss_end_mb"] = _rss_mb()
    return out


#: llvmpipe frames per target between two renderlab renders (a frame is much shorter).
_GL_FRAMES_PER_ROUND = 3


def _status_mb(*fields) -> list:
    """Fields of /proc/self/status (VmHWM, VmRSS, RssFile...) in MB; None if unreadable."""
    try:
        with open("/proc/self/status") as fh:
            rows = dict(line.split(":", 1) for line in fh if ":" in line)
        return [int(rows[f].split()[0]) / 1024.0 for f in fields]
    except (OSError, KeyError, ValueError):
        return [None] * len(fields)


def memory_probe(case: dict) -> dict:
    """Peak RSS of one render over the running renderlab (see the module docstring).

    ``rss_import_mb``: after import and the Scene; ``rss_runtime_mb``: after the tiny
    render loaded the kernels (numba, LLVM, their code pages; ``shared_mb`` of it is
    file-backed, mostly libllvmlite's code); ``rss_peak_mb``: peak RSS during the scene's
    render; ``render_peak_mb``: that peak less ``rss_runtime_mb``. The geometry comes from
    the disk cache when it holds it (``geometry_source``), as in a second run.
    """
    import dataclasses
    import gc

    import renderlab
    from benchmarks.bench_scenes import build
    from renderlab.scene import geometry_cache

    scene = build(case["scene"], width=case["width"], height=case["height"],
                  visibility=case["visibility"], shading=case["shading"],
                  triangles=case.get("triangles"))
    out = {"rss_import_mb": _rss_mb()}
    # same shape kinds and methods, a few thousand faces: loads the same kernels
    tiny = build("uv-sphere" if case["scene"] == "uv-sphere" else "sphere-20k", width=16,
                 height=16, visibility=case["visibility"], shading=case["shading"],
                 triangles=2_000)
    renderlab.render(tiny)
    geometry_cache.clear_memory()
    gc.collect()
    runtime, shared = _status_mb("VmRSS", "RssFile")
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")  # resets VmHWM to the current RSS
    except OSError as e:
        return {**out, "error": f"cannot reset the peak RSS: {e}"}
    result = renderlab.render(scene)
    peak, shared_end = _status_mb("VmHWM", "RssFile")
    geo = result.geometry
    out.update(rss_runtime_mb=runtime, shared_mb=shared, shared_end_mb=shared_end,
               rss_peak_mb=peak, render_peak_mb=peak - runtime, faces=int(geo.n_faces),
               geometry_source=next((st.why for st in result.plan.steps
                                     if st.stage == "geometry"), None),
               mesh_bytes=_nbytes(geo, [f.name for f in dataclasses.fields(geo)]),
               frame_bytes=_nbytes(result.fragments, ("prim", "depth", "bary"))
               + _nbytes(result, ("image", "alpha", "depth", "object_id")))
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    case = json.loads(argv[0])
    try:
        out = memory_probe(case) if case.get("probe") == "memory" else run(case)
    except Exception as e:  # noqa: BLE001 - reported as the case's result, one line
        out = {"error": f"{type(e).__name__}: {e}".splitlines()[0][:300]}
    print("@@" + json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
