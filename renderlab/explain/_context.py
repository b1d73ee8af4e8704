"""What every figure module of :mod:`renderlab.explain` gets: the recorded run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Context", "reshade"]


@dataclass
class Context:
    """One recorded render and the explain options.

    Attributes
    ----------
    scene : Scene
    result : renderlab.pipeline.Result
        From ``render(scene, record=...)``: ``result.record`` holds ``front_mask`` and what
        the visibility method recorded.
    row : int
        The scan-line figure's pixel row.
    reference : None, False, str or Path
        See :func:`renderlab.explain.explain`.
    """

    scene: object
    result: object
    row: int
    reference: object = None

    def reshade(self, fragments) -> np.ndarray:
        """:func:`reshade` with this context: for the figure modules of method packages,
        which may not import :mod:`renderlab.explain`."""
        return reshade(self, fragments)


def reshade(ctx: Context, fragments) -> np.ndarray:
    """Shade and resolve ``fragments`` exactly as the pipeline does for ``ctx``'s render.

    Parameters
    ----------
    ctx : Context
    fragments : FragmentBuffer
        Of the render's size (e.g. a partial painting of the depth sort).

    Returns
    -------
    (H, W, 3) float32
        Linear RGB over the background, depth cued like the render (the pipeline's
        shade -> resolve -> depth cue steps, same inputs).
    """
    from renderlab.raster.resolve import resolve
    from renderlab.scene.lights import light_table, material_table
    from renderlab.shading.stage import shade

    r, scene = ctx.result, ctx.scene
    materials = material_table(scene.materials, r.geometry.material_names)
    lights = light_table(scene.lights)
    rgb, alpha = shade(fragments, r.geometry, r.camera, materials, lights, r.plan.specular,
                       r.plan.object_shading, {})
    image, _cov, depth, _oid = resolve(fragments, rgb, r.geometry.face_object,
                                       scene.image.background, alpha)
    if scene.render.depth_cue is not None:
        from renderlab.color.depth_cue import apply_depth_cue

        image = apply_depth_cue(image, depth, scene.image.background, scene.render.depth_cue)
    return image
