# Every visible-surface method on one scene: `renderlab sweep configs/experiments/visibility-methods.yaml`
# (add --compare to score each against the one textbook reference they all share).
# A concave ring around an interpenetrating pair (a box pushed through a ball) over a floor:
# back-face culling alone (backface_only) shows the ring's far inside, the naive painter's
# order would mis-sort the pair, and the others agree on every pixel's visible surface.
image: {width: 320, height: 240, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0, 2.6, 6], target: [0, 0.4, 0], fov: 40}
materials:
  ring: {kd: [0.8, 0.55, 0.15], ks: 0.3, shininess: 30}
  ball: {kd: [0.7, 0.12, 0.1], ks: 0.4, shininess: 40}
  box: {kd: [0.15, 0.35, 0.8], ks: 0.2, shininess: 20}
  floor: {kd: 0.55}
objects:
  - {name: ring, shape: {type: torus, major: 1.6, minor: 0.35, segments: 48, rings: 24}, material: ring, smooth: true, transform: {rotate: {axis: [1, 0, 0], angle: 20}, translate: [0, 0.5, 0]}}
  - {name: ball, shape: {type: sphere, subdivisions: 3}, material: ball, smooth: true, transform: {scale: 0.6, translate: [-0.2, 0.5, 0]}}
  - {name: box, shape: {type: cube}, material: box, transform: {scale: [0.7, 0.3, 0.3], rotate: {axis: [0, 1, 0], angle: 25}, translate: [0.35, 0.55, 0.1]}}
  - {name: floor, shape: {type: plane, size: [8, 8]}, material: floor, transform: {translate: [0, -0.5, 0]}}
lights:
  - {type: ambient, intensity: 0.1}
  - {type: point, position: [3, 5, 4], intensity: 40}
render: {visibility: zbuffer, shading: phong}
sweep:
  render.visibility: [all]
