# A tube light with shadows: a long thin distributed (area) source 3 x 0.12 hanging over a
# diffuse floor, with a ball and a box under it. The course approximates it by N = 64 point
# sub-lights on a grid along its length, each of intensity L * A/N * cos(theta_light); the
# textbook reference integrates the rectangle itself, so the comparison shows the discretization.
# The pool of light is elongated along the tube, and here the ball and the box cast soft
# shadows: render.shadows: ray shadows each sub-light, so the penumbrae come out; the
# textbook reference casts a shadow ray to each of its points on the rectangle.
image: {width: 320, height: 240, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0.8, 3.2, 5.5], target: [0, 0.4, 0], fov: 45}
materials:
  floor: {kd: 0.7}
  ball: {kd: [0.75, 0.3, 0.2], ks: 0.15, shininess: 8}
  box: {kd: [0.25, 0.45, 0.7]}
objects:
  - {name: ground, shape: {type: plane, size: [8, 8]}, material: floor}
  - {name: ball, shape: {type: sphere, subdivisions: 4}, material: ball, smooth: true, transform: {scale: 0.5, translate: [-0.9, 0.5, 0.3]}}
  - {name: box, shape: {type: cube}, material: box, transform: {scale: 0.35, rotate: {axis: [0, 1, 0], angle: 25}, translate: [1.0, 0.35, -0.2]}}
lights:
  - {type: ambient, intensity: 0.04}
  # u x v = [0, -0.36, 0]: the tube emits downwards
  - {type: area, center: [0, 2.2, 0], u: [3, 0, 0], v: [0, 0, 0.12], radiance: [16, 15, 13], samples: 64}
render: {visibility: zbuffer, shading: phong, shadows: ray}
reference: {spp: 1024}
# measured: rmse 0.0068 (silhouettes and the box's creases; p50 5.5e-5 with the penumbrae),
# 0 visible-object mismatches
expect: {max_rmse: 0.01, max_visibility_mismatch: 0.001}
