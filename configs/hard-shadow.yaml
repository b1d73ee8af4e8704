# A hard shadow: a ball and a box on a floor under one point light, shadowed by shadow
# rays through the scene's BVH (render.shadows: ray), beyond the course's local model.
# The umbra of the ball is the disc the light's tangent cone cuts from the floor; the
# textbook reference casts its own shadow rays (Mitsuba's ray_test), so the comparison is
# like for like. `renderlab render configs/hard-shadow.yaml --set render.shadows=shadow_map`
# draws the same shadow from a cube map instead.
image: {width: 320, height: 240, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0.8, 3.4, 5.5], target: [0, 0.3, 0], fov: 45}
materials:
  floor: {kd: 0.7, ka: 0.7}
  ball: {kd: [0.75, 0.3, 0.2], ks: 0.2, shininess: 16}
  box: {kd: [0.25, 0.45, 0.7]}
objects:
  - {name: ground, shape: {type: plane, size: [8, 8]}, material: floor}
  - {name: ball, shape: {type: sphere, subdivisions: 4}, material: ball, smooth: true, transform: {scale: 0.5, translate: [-0.7, 0.5, 0.3]}}
  - {name: box, shape: {type: cube}, material: box, transform: {scale: 0.35, rotate: {axis: [0, 1, 0], angle: 25}, translate: [0.9, 0.35, -0.3]}}
lights:
  - {type: ambient, intensity: 0.08}
  - {type: point, position: [-1.5, 4.0, 1.5], intensity: [30, 28, 25]}
render: {visibility: zbuffer, shading: phong, samples: 4, shadows: ray}
reference: {spp: 1024}
# measured: rmse 0.0051 (p50 1.7e-6: edges and the shadow's rim only, 4 samples a pixel
# against a box-filtered reference); the visible object differs in 0.21 % of the pixels,
# all on silhouettes (a pixel's first sample against its centre)
expect: {max_rmse: 0.008, max_visibility_mismatch: 0.004}
