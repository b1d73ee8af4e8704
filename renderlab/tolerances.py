"""Every numerical tolerance renderlab uses, in one place, each with the reason for its value.

numba kernels read module globals as compile-time constants but cannot read attributes of
a Python object, so a numba module keeps a module-level alias read from :data:`TOL`
(``_PLANE_EPS = TOL.plane_side``). The value is compiled into the kernel; its on-disk cache
is keyed on this file too, as on every module the numba module imports
(:func:`renderlab._jit.key_cache_on_imports`), so a changed tolerance recompiles it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TOL", "Tolerances"]


@dataclass(frozen=True)
class Tolerances:
    #: A normal shorter than this is treated as zero (degenerate face, cancelling normals):
    #: far below any real mesh's feature size squared, far above float64 round-off.
    zero_normal: float = 1e-12
    #: Triangles whose doubled area (|cross|) is below this fraction of the squared longest
    #: edge are degenerate: their normal is round-off, not geometry.
    degenerate_area: float = 1e-12
    #: Back-face test: |V.N| below this times |V||N| counts as edge-on (the course's
    #: "V.N = 0, on the line of view"); such faces are kept, since they cover no area.
    edge_on: float = 1e-12
    #: Vertices closer than this (relative to the mesh's bounding-box diagonal) are
    #: treated as coincident when merging for smooth normals and closed-mesh checks.
    merge_vertices: float = 1e-9
    #: A vertex-normal (or polygon-normal) sum shorter than this fraction of the total
    #: weight summed into it has cancelled (faces back to back, a bow-tie polygon): its
    #: direction would be round-off amplified ~1e7 times, so the largest incident face's
    #: normal is used instead.
    cancelling_normals: float = 1e-9
    #: Smooth objects: a face corner whose vertex normal has a cosine with its face normal
    #: below this points against the face (faces wound both ways sharing vertices, a
    #: cancelling sum's largest-face fallback) and gets its own vertex with the smooth
    #: normal of the faces on its side. Above zero, because a vertex normal from a sum just
    #: above ``cancelling_normals`` has a direction error up to ~1e-16 / 1e-9 = 1e-7, so a
    #: cosine below 1e-6 may be round-off of "against"; real smooth corners (a cube's
    #: 0.577, a narrow cone tip's sin(half angle)) are far above it.
    normal_against_face: float = 1e-6
    #: Written-out polygons: a vertex off the polygon's plane by more than this fraction of
    #: the polygon's size is non-planar (warned: fan triangulation then bends it). Scene
    #: files type coordinates with ~6 significant digits, so smaller deviations are typing.
    polygon_planarity: float = 1e-6
    #: Written-out polygons: a corner whose turn (e_in x e_out . n) is below minus this
    #: times |e_in||e_out| is reflex, making the polygon non-convex (warned); collinear
    #: corners within it count as convex, for the same typing-precision reason.
    polygon_convexity: float = 1e-6
    #: Guard band G of the homogeneous clipper: triangles are clipped against |x|, |y| <= G w
    #: (besides near and far), never against the viewport itself. Large enough that almost
    #: no triangle needs it (the viewport is |x|, |y| <= w), small enough that raster
    #: coordinates stay below ~G * size, where float64 edge functions keep ~1e-5 pixel^2
    #: absolute precision at 4k images.
    guard_band: float = 256.0
    #: Rasterizer spans: an edge narrows a sample row's column span only where
    #: |B| > this * |A|; nearly horizontal edges give unstable crossings and are left to the
    #: exact per-sample edge test (the span is only a speed-up, never decides coverage).
    span_slope: float = 1e-6
    #: Depth sort: a corner within this of a triangle's plane, relative to
    #: |z0| + |gx dx| + |gy dy| + |z| + 1 (NDC z is O(1)), is on the plane. Far above the
    #: float64 round-off of the plane evaluation, so triangles that share corners (every
    #: mesh) are still ordered by tests 4 and 5; far below any depth step that matters: a
    #: wrong call only swaps surfaces whose depths at a sample agree to ~1e-10, a tie.
    plane_side: float = 1e-10
    #: Depth sort: image-plane line tolerance of the cycle-breaking split along an edge
    #: line, in pixels (the edge function is compared with this times |dx| + |dy| of the
    #: edge): a corner that close to the line is on it, and a split needs corners strictly
    #: on both sides, so round-off never cuts a sliver piece.
    split_line: float = 1e-9
    #: Area subdivision, condition 3 ("a surrounding surface obscures all the others"):
    #: absolute slack (NDC units) added to the depth comparison on top of the per-triangle
    #: rounding bounds, so the condition only fires when the surrounding surface is
    #: strictly nearer; a near-tie goes on to subdivision and the exact per-sample resolve.
    obscure_depth_slack: float = 1e-12
    #: Scan-line: safety factor on the rounding bounds (incremental walk, the depth
    #: buffer's expression, the plane gradients) that make each polygon's depth ``guard``;
    #: candidates closer than the summed guards are re-evaluated exactly, so a generous
    #: factor only costs rechecks, while a bound that is too small would break exactness.
    depth_guard_factor: float = 8.0
    #: Written-out polygons: absolute slack (radians) on the summed turning angle in the
    #: "wound twice" test (> 2 pi (1 + polygon_convexity)), covering the round-off of
    #: adding one arctan2 per corner.
    winding_slack: float = 1e-9
    #: Scene file: a vector (rotation axis, light direction, an area light's u x v, the
    #: camera's target - origin and up) shorter than this is zero: there is no direction to
    #: normalize. Coordinates are typed with a few digits, so any real vector is far longer.
    zero_vector: float = 1e-12
    #: Scene file: camera up is parallel to the view direction when
    #: |d x up| <= this * |d| |up| (the sine of their angle): the camera basis would be
    #: round-off amplified beyond use.
    parallel_up: float = 1e-9
    #: Scene file: a scale component smaller than this in magnitude is zero: a zero scale
    #: flattens the object and its normal transform (the inverse transpose) is singular.
    zero_scale: float = 1e-12
    #: Scene file and mesh files: the largest magnitude of any number (coordinates, sizes,
    #: scales, intensities, coefficients). A vertex times a scale, plus a translation, then
    #: stays below ~2e30, inside float32's 3.4e38 (the depth buffer and the EXR's type) with
    #: room for sums over lights; the geometry stage's highest-degree terms (|e1 x e2|^2,
    #: of degree 4 in the world coordinates) stay below ~1e122, far inside float64's 1.8e308.
    #: Real scenes are written in units near 1: a light-year is ~1e13 metres.
    max_magnitude: float = 1e15
    #: Perspective cameras: the largest far / near. The depth test compares NDC z in
    #: float64, where z = A - B / depth is crowded against 1 (spacing 1.1e-16): depths at the
    #: far plane are resolved only to ~1.1e-16 * far / near relative. With far / near <= 1e9
    #: that is ~1.1e-7, float32's own precision (eps 1.2e-7, the stored depth buffer and the
    #: EXR's Z), so the test never confuses depths the stored buffer tells apart; beyond it,
    #: near 1e-14 with far 100 gives the wrong surface on hundreds of pixels.
    max_far_near: float = 1e9
    #: Reports: the largest fraction of pixels away from silhouettes whose visible object
    #: differs from the reference's for a method's error to be compared with Mitsuba's.
    #: Correct methods differ only where a pixel-centre ray and the samples round an edge
    #: differently (within a pixel of a silhouette, excluded); 1e-3 leaves room for a few
    #: sliver pixels, while a wrong method (back-face culling alone on a concave object)
    #: shows a whole inner surface, percents of the image.
    visibility_interior_mismatch: float = 1e-3
    #: Fast Phong: the readable reference against the kernel, relative to the pixel's
    #: value (and absolute below 1). Both evaluate the same quadratics in float64 but in
    #: a different order (the Taylor coefficients from truncated series in numpy, against
    #: the kernel's derivative jets; forward differences in one chain per run, against
    #: four interleaved ones; ``**`` against repeated squaring), so they agree to ~1e-13
    #: relative before the result is rounded to float32; a difference that close to a
    #: float32 rounding boundary flips one unit in the last place (6e-8 relative). 1e-6
    #: leaves room for that and for shininess raising a 1e-13 cosine error a hundredfold,
    #: and is far below a wrong term (a dropped Taylor coefficient changes highlights by
    #: percents).
    fast_phong_reference: float = 1e-6
    #: Shadow rays: a ray leaves its surface point this fraction of the scene's size along
    #: the face normal, towards the light. The point lies on its face's plane only to
    #: rounding (float32 barycentrics, ~6e-8 of the face's size), so a ray started on the
    #: plane can hit its own or a neighbouring face at t ~ 0 ("shadow acne"); 1e-6 of the
    #: scene is ten times that rounding on a face a tenth of the scene, and far below any
    #: gap between an occluder and its receiver that a scene draws.
    shadow_offset: float = 1e-6
    #: Shadow maps: the slope-scaled bias grows with the receiver's depth gradient over the
    #: map (tan of the angle between N and L on the map's axis), which is infinite at
    #: grazing light. Capped at tan(85 deg): past it the bias would lift shadows off their
    #: contact lines by tens of texels, while N.L < cos(85 deg) = 0.087 lights the point
    #: at under a tenth of full strength anyway.
    shadow_max_slope: float = 11.43
    #: Shadow cube maps: the near plane as a fraction of the far one (when no geometry
    #: bounds it from below). Geometry nearer the light than this is clipped and casts
    #: nothing; far / near = 1e6 is far inside ``max_far_near`` (the depth test's
    #: resolution), so depths at the far plane stay resolved to ~1e-10 relative.
    shadow_near_fraction: float = 1e-6
    #: A-buffer, ``render.coverage: exact``: two fragments of a pixel whose clipped
    #: polygons overlap by less than this area (in pixels) do not overlap. Triangles that
    #: share an edge meet along a line, whose clipped "overlap" is round-off of ~1e-16 of
    #: the pixel; counting it would only add inclusion-exclusion terms of that size, while
    #: a real overlap this small changes no 8-bit colour (1/255 = 4e-3).
    coverage_overlap: float = 1e-12


TOL = Tolerances()
