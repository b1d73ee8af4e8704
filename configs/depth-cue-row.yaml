# Depth cueing: a row of balls and boxes receding from the camera over a long floor. The
# intensity factor falls linearly from max = 1 at depth near = 4 to min = 0.15 at far = 20
# (clamped outside), and each surface blends toward the background (a pale haze here):
# colour = f * c + (1 - f) * background. The reference applies the same blend to its own
# depth (distance along the camera's forward axis).
image: {width: 320, height: 200, background: [0.62, 0.66, 0.74]}
camera: {type: perspective, origin: [4.5, 2.4, 4], target: [-1.2, 0.3, -8], fov: 40}
materials:
  red: {kd: [0.8, 0.15, 0.1], ks: 0.3, shininess: 30}
  gold: {kd: [0.8, 0.6, 0.15], ks: 0.3, shininess: 30}
  green: {kd: [0.15, 0.65, 0.25]}
  blue: {kd: [0.15, 0.3, 0.8], ks: 0.3, shininess: 30}
  floor: {kd: 0.5}
objects:
  - {name: floor, shape: {type: plane, size: [6, 36]}, material: floor, transform: {translate: [0, 0, -12]}}
  - {name: ball0, shape: {type: sphere, subdivisions: 4}, material: red, smooth: true, transform: {scale: 0.6, translate: [0, 0.6, 0]}}
  - {name: box1, shape: {type: cube}, material: green, transform: {scale: 0.55, rotate: {axis: [0, 1, 0], angle: 30}, translate: [0, 0.55, -4]}}
  - {name: ball2, shape: {type: sphere, subdivisions: 4}, material: gold, smooth: true, transform: {scale: 0.6, translate: [0, 0.6, -8]}}
  - {name: box3, shape: {type: cube}, material: green, transform: {scale: 0.55, rotate: {axis: [0, 1, 0], angle: 30}, translate: [0, 0.55, -12]}}
  - {name: ball4, shape: {type: sphere, subdivisions: 4}, material: blue, smooth: true, transform: {scale: 0.6, translate: [0, 0.6, -16]}}
  - {name: box5, shape: {type: cube}, material: green, transform: {scale: 0.55, rotate: {axis: [0, 1, 0], angle: 30}, translate: [0, 0.55, -20]}}
lights:
  - {type: ambient, intensity: 0.15}
  - {type: directional, direction: [-0.5, -1, -0.4], intensity: 0.8}
render:
  visibility: zbuffer
  shading: phong
  depth_cue: {near: 4, far: 20, min: 0.15, max: 1.0}
# measured: rmse 0.0074 (silhouettes: one sample per pixel against a box-filtered
# reference), 0 visible-object mismatches; without the cue the interior is off by 0.058
expect: {max_rmse: 0.011, max_visibility_mismatch: 0.001}
