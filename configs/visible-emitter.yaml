# A surface the camera sees glow: a lamp's shade (materials.<m>.emission) over a floor lit
# by a point light inside it. Emission is what the surface sends to the eye itself, added
# after shading and shadows; it lights nothing else (the point light does the lighting).
image: {width: 320, height: 240, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0, 2.2, 4.5], target: [0, 0.7, 0], fov: 45}
materials:
  floor: {kd: 0.7}
  shade: {kd: 0.1, emission: [2.0, 1.6, 1.0]}
  post: {kd: [0.3, 0.3, 0.35], ks: 0.4, shininess: 40}
objects:
  - {name: ground, shape: {type: plane, size: [8, 8]}, material: floor}
  - {name: post, shape: {type: cylinder, segments: 32}, material: post, smooth: true, transform: {scale: [0.05, 0.6, 0.05], translate: [0, 0.6, 0]}}
  - {name: shade, shape: {type: cone, segments: 48, cap: false}, material: shade, smooth: true, transform: {scale: [0.5, 0.35, 0.5], translate: [0, 1.45, 0]}}
lights:
  - {type: ambient, intensity: 0.05}
  - {type: point, position: [0, 1.3, 0], intensity: [6, 5, 4]}
render: {visibility: zbuffer, shading: phong, samples: 4, shadows: ray}
reference: {spp: 1024}
# measured: rmse 0.0099 (p50 8e-8: silhouettes and the bright rim of the shade only),
# 0.08 % visible-object mismatches
expect: {max_rmse: 0.015, max_visibility_mismatch: 0.002}
