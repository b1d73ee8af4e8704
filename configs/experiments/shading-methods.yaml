# Every shading method on one scene: `renderlab sweep configs/experiments/shading-methods.yaml`
# (add --compare: the points differ only in the shading method, so they share one reference).
# A coarse sphere (subdivision 2) and a torus under one point light: faceting (flat), the
# Gouraud highlight lost between vertices, Phong's highlight, and fast Phong's Taylor error.
image: {width: 320, height: 200, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0, 1.2, 6], target: [0, 0, 0], fov: 36}
materials:
  red: {kd: [0.7, 0.12, 0.1], ks: 0.5, shininess: 40}
  teal: {kd: [0.1, 0.55, 0.5], ks: 0.5, shininess: 60}
objects:
  - {name: ball, shape: {type: sphere, subdivisions: 2}, material: red, smooth: true, transform: {translate: [-1.3, 0, 0]}}
  - {name: ring, shape: {type: torus, major: 0.8, minor: 0.3, segments: 32, rings: 16}, material: teal, smooth: true, transform: {rotate: {axis: [1, 0, 0], angle: 60}, translate: [1.3, 0, 0]}}
lights:
  - {type: ambient, intensity: 0.08}
  - {type: point, position: [3, 4, 6], intensity: 60}
render: {visibility: zbuffer, shading: phong}
sweep:
  render.shading: [all]
