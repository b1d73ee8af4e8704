"""Ray-casting figure: what each pixel's rays cost, as heatmaps of the bounding boxes they
entered and the triangles they tested, beside the totals a brute-force caster would pay."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image

__all__ = ["explain_part", "describe"]


def explain_part(ctx):
    """The traversal-cost figure and its numbers.

    Returns
    -------
    figures : dict
        ``ray_casting_cost``: (file name, PNG bytes).
    numbers : dict
        ``rays``, ``boxes_entered``, ``triangles_tested`` (totals), ``tests_per_ray``,
        ``brute_force_tests`` (rays x listed triangles: every ray testing every
        triangle), ``bvh`` (nodes, depth, leaves, build seconds).
    """
    r = ctx.result
    rec = r.record
    visits = np.asarray(rec["ray_visits"], np.int64)
    tests = np.asarray(rec["ray_tests"], np.int64)
    h, w = visits.shape
    rays = h * w * r.plan.samples
    listed = int(rec["listed"])
    fig, axes = new_figure(11, 5.5 * h / w + 1.2, ncols=2)
    for ax, data, title, label in (
            (axes[0], visits, f"BVH boxes entered: {int(visits.sum())} in all",
             "boxes entered per pixel"),
            (axes[1], tests, f"triangles tested: {int(tests.sum())} in all",
             "triangle tests per pixel")):
        im = show_image(ax, data, title, cmap="magma", vmin=0, vmax=max(1, int(data.max())))
        fig.colorbar(im, ax=ax, shrink=0.8, label=label)
    fig.suptitle(f"ray casting: {rays} rays ({r.plan.samples} per pixel) through a BVH of "
                 f"{rec['bvh']['nodes']} nodes, depth {rec['bvh']['depth']}", fontsize=10)
    numbers = {"rays": rays, "boxes_entered": int(visits.sum()),
               "triangles_tested": int(tests.sum()),
               "tests_per_ray": float(tests.sum() / rays) if rays else 0.0,
               "brute_force_tests": rays * listed, "bvh": dict(rec["bvh"])}
    return {"ray_casting_cost": ("ray_casting_cost.png", png_bytes(fig))}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the cost figure."""
    if name != "ray_casting_cost":
        return ""
    return (f"{numbers['tests_per_ray']:.2f} triangle tests per ray, against "
            f"{numbers['brute_force_tests']} for testing every triangle")
