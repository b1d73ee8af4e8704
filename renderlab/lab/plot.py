"""The lab's time-against-error points and their grouping into one plot per scene.

A render is timed by :func:`renderlab.pipeline.time_render`: one untimed first call, then
:data:`LAB_REPEAT` timed ones. A point's time is the median of the timed calls (with their
minimum and maximum); the first call (the process's cold render: kernels loaded, geometry
built) is kept in the point's ``timing`` as ``first_s`` and never plotted. :func:`plot_json`
groups the points by scene (one plot each; scenes are never mixed) and, inside a scene, by
method (visibility + shading: the legend).
"""

from __future__ import annotations

__all__ = ["LAB_REPEAT", "method_of", "make_point", "plot_json"]

#: Timed renders after the untimed first one, per job; few, since the page renders on
#: every change and waits for all of them.
LAB_REPEAT = 3
#: Overrides that make a point's method or are the lab's own (``sweep=null`` shows a
#: sweep's base scene); the others are the point's "choices".
_NOT_CHOICES = ("render.visibility", "render.shading", "sweep")


def method_of(plan) -> dict:
    """A plan's method as the legend names it.

    Parameters
    ----------
    plan : renderlab.plan.Plan

    Returns
    -------
    dict
        ``{"visibility", "shading", "name"}``: the visibility method that ran, each shading
        method used, and ``"zbuffer + phong"`` (shading methods joined by ``/``).
    """
    shading = list(plan.shading_methods)
    return {"visibility": plan.visibility_run, "shading": shading,
            "name": f"{plan.visibility_run} + {'/'.join(shading)}"}


def make_point(job_id: int, scene_id: str, plan, timing, rmse, page_overrides) -> dict:
    """One render's point.

    Parameters
    ----------
    job_id : int
    scene_id : str
    plan : renderlab.plan.Plan
    timing : renderlab.timing.RenderTiming
        From ``time_render(scene, LAB_REPEAT)``; its ``render`` spread is what is plotted.
    rmse : float or None
        None without a reference: listed, not plotted.
    page_overrides : list of str
        The page's overrides (not the command line's).

    Returns
    -------
    dict
        ``job``, ``scene``, ``method``, ``visibility``, ``shading``, ``choices``, ``label``,
        ``seconds`` (the warm median), ``min_seconds``, ``max_seconds``, ``n``, ``timing``
        (:meth:`RenderTiming.as_dict`, with the cold ``first_s``), ``rmse``.
    """
    method = method_of(plan)
    choices = [o for o in page_overrides if o.split("=", 1)[0] not in _NOT_CHOICES]
    spread = timing.render
    return {"job": job_id, "scene": scene_id, "method": method["name"],
            "visibility": method["visibility"], "shading": method["shading"],
            "choices": choices,
            "label": method["name"] + (f", {', '.join(choices)}" if choices else ""),
            "seconds": spread.median, "min_seconds": spread.min, "max_seconds": spread.max,
            "n": spread.n, "timing": timing.as_dict(), "rmse": rmse}


def plot_json(points) -> dict:
    """The points as the page plots them: one group per scene, in the order first rendered,
    in it one per method, in the order first rendered, in it the points in job order.

    Parameters
    ----------
    points : iterable of dict
        :func:`make_point`'s.

    Returns
    -------
    dict
        ``{"repeat", "x", "y", "what", "scenes": [{"scene", "plotted", "unplotted",
        "methods": [{"method", "visibility", "shading", "points": [...]}]}]}``;
        ``plotted`` counts the points with an RMSE.
    """
    scenes: dict = {}
    for p in sorted(points, key=lambda p: p["job"]):
        methods = scenes.setdefault(p["scene"], {})
        m = methods.setdefault(p["method"], {"method": p["method"], "visibility": p["visibility"],
                                             "shading": p["shading"], "points": []})
        m["points"].append(p)
    out = []
    for scene, methods in scenes.items():
        every = [p for m in methods.values() for p in m["points"]]
        plotted = sum(1 for p in every if p["rmse"] is not None)
        out.append({"scene": scene, "methods": list(methods.values()), "plotted": plotted,
                    "unplotted": len(every) - plotted})
    return {"repeat": LAB_REPEAT,
            "x": f"render time (ms), median of {LAB_REPEAT} warm renders",
            "y": "RMSE against the reference",
            "what": (f"each render is timed as renderlab times every render: one untimed "
                     f"first call (cold: kernels loaded, geometry built; shown apart, never "
                     f"plotted), then {LAB_REPEAT} timed calls; a point is their median, "
                     f"its bar their minimum to maximum"),
            "scenes": out}
