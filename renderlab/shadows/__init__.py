"""Shadows: beyond the course's local model, each light reaches only the points it can see.

``render.shadows`` (or a light's own ``shadows``) picks how a sample finds out:

* ``ray`` (:mod:`.rays`): a shadow ray from the sample to each of the light's sources
  through the scene's BVH; exact. An area light is shadowed per sub-light, so its shadows
  have penumbrae.
* ``shadow_map`` (:mod:`.shadow_map`): the depth buffer rendered from the light (a cube
  map for a point source, one orthographic map for a parallel one), looked up per sample
  with a slope-scaled bias and percentage-closer filtering.

Either gives, per sample and light, the visible fraction v in [0, 1]. How it enters the
picture is one rule for every shading method (:mod:`.stage`): the method shades as
without shadows; then, where a light is not fully visible, the same method shades that
sample again with that light alone, and ``(1 - v)`` times that colour is taken away. A
sample every light reaches is therefore exactly its unshadowed value, and flat, Gouraud,
Phong and fast Phong each show the shadow with their own light: Gouraud's is the light's
share of the interpolated vertex colours, Phong's that of the sample.
"""

from renderlab.shadows.stage import ShadowGroup, Shadows, prepare_shadows

__all__ = ["ShadowGroup", "Shadows", "prepare_shadows"]
