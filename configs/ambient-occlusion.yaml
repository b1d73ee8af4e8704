# Ambient occlusion: a ball on a floor beside a wall, lit by the ambient term alone (a
# uniform sky), render.ambient_occlusion darkening it where the hemisphere is hidden: the
# contact shadow under the ball and the crease along the wall. Beyond the course's model,
# whose ambient term is the same everywhere. The textbook reference occludes its ambient
# term with one cosine-weighted ray a sample, so its 1024 spp are the same integral.
image: {width: 320, height: 240, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [2.5, 2.2, 4.0], target: [0, 0.5, 0], fov: 45}
materials:
  floor: {kd: 0.7}
  wall: {kd: [0.6, 0.55, 0.5]}
  ball: {kd: [0.75, 0.3, 0.2]}
objects:
  - {name: ground, shape: {type: plane, size: [8, 8]}, material: floor}
  - {name: wall, shape: {type: plane, size: [8, 3]}, material: wall, transform: {rotate: {axis: [1, 0, 0], angle: 90}, translate: [0, 1.5, -1.2]}}
  - {name: ball, shape: {type: sphere, subdivisions: 4}, material: ball, smooth: true, transform: {scale: 0.5, translate: [0, 0.5, 0]}}
lights:
  - {type: ambient, intensity: 1.0}
render: {visibility: zbuffer, shading: phong, samples: 4, ambient_occlusion: {rays: 64}}
reference: {spp: 1024}
# measured: rmse 0.0061 (p50 3.4e-3: 64 hemisphere rays a sample against the reference's
# 1024 one-ray samples, both Monte Carlo), 0.15 % visible-object mismatches (silhouettes)
expect: {max_rmse: 0.01, max_visibility_mismatch: 0.003}
