# Anti-aliasing: render.samples 1, 4 and 16 for the depth buffer and the A-buffer:
# `renderlab sweep configs/experiments/samples.yaml --compare` (one reference for all six:
# samples and the method are renderlab's choices; the reference is box-filtered).
# Thin, high-contrast edges (a tilted box and a thin pole before a bright wall) make the
# staircase visible at 1 sample; everything is opaque, so the two methods differ only in
# how they resolve sub-pixel coverage (at 1 sample the A-buffer runs the depth buffer).
image: {width: 240, height: 180, background: [0.9, 0.9, 0.85]}
camera: {type: perspective, origin: [0, 1.0, 5], target: [0, 0.5, 0], fov: 40}
materials:
  dark: {kd: 0.08, ks: 0.2, shininess: 20}
  wall: {kd: 0.85}
  red: {kd: [0.8, 0.1, 0.1]}
objects:
  - {name: box, shape: {type: cube}, material: dark, transform: {scale: [0.8, 0.5, 0.5], rotate: {axis: [0, 0, 1], angle: 12}, translate: [-0.5, 0.6, 0]}}
  - {name: pole, shape: {type: cylinder, segments: 16}, material: red, transform: {scale: [0.04, 1.2, 0.04], rotate: {axis: [0, 0, 1], angle: -8}, translate: [1.1, 0.6, 0.5]}}
  - {name: wall, shape: {type: plane, size: [8, 5]}, material: wall, transform: {rotate: {axis: [1, 0, 0], angle: 90}, translate: [0, 1, -1.5]}}
lights:
  - {type: ambient, intensity: 0.2}
  - {type: directional, direction: [-0.3, -0.6, -1], intensity: 0.8}
render: {visibility: zbuffer, shading: phong}
sweep:
  render.visibility: [zbuffer, abuffer]
  render.samples: [1, 4, 16]
