# A ceiling lamp that is its own light: an emissive panel (materials.panel.emission) and an
# area light taken from it (lights[1].from_object), so the light is the panel's face after
# its transform, with the emission over pi as its radiance (the course's light units). The
# panel is a plane turned to face down; the camera sees it glow, the floor and the ball are
# lit by it, and its shadow rays pass through the panel itself (its sub-lights lie on it)
# but not through the ball.
image: {width: 320, height: 240, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0.6, 1.5, 4.5], target: [0, 0.9, 0], fov: 50}
materials:
  floor: {kd: 0.7}
  ball: {kd: [0.75, 0.3, 0.2], ks: 0.15, shininess: 8}
  panel: {kd: 0.0, ka: 0.0, emission: [12.0, 11.1, 9.6]}
objects:
  - {name: ground, shape: {type: plane, size: [8, 8]}, material: floor}
  - {name: ball, shape: {type: sphere, subdivisions: 4}, material: ball, smooth: true, transform: {scale: 0.5, translate: [0.3, 0.5, 0.2]}}
  # the plane faces +y; turned half a turn about x it faces down, 1.2 x 0.6 at height 2.2
  - {name: panel, shape: {type: plane, size: [1.2, 0.6]}, material: panel, transform: {rotate: {axis: [1, 0, 0], angle: 180}, translate: [0, 2.2, 0]}}
lights:
  - {type: ambient, intensity: 0.04}
  - {type: area, from_object: panel, samples: 16}
render: {visibility: zbuffer, shading: phong, samples: 4, shadows: ray}
reference: {spp: 1024}
# The panel glows at 12 against a near-black background, so its few edge pixels (4 samples
# a pixel against the reference's box filter) hold most of the RMSE (0.066); the gates are
# on the rest: p99 0.0070 and 0.0019 of pixels seeing another object, when committed.
expect: {p99_abs_error: 0.012, max_visibility_mismatch: 0.003}
