# A tube light with shadows: a long thin distributed (area) source 3 x 0.12 hanging over a
# diffuse floor, with a ball and a box under it that cast soft shadows. Its diffuse term is
# exact (Lambert's formula for the rectangle, sampling: exact); render.shadows: ray casts a
# shadow ray to each of its N = 64 sub-lights and takes out the hidden fraction of that
# exact term, so the penumbrae come out. The textbook reference casts a shadow ray to each
# of its own points on the rectangle.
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
