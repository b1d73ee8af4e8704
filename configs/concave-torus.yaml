# A torus is concave: back-face culling alone (visibility: backface_only, triangles drawn
# in submitted order) leaves far parts of the ring painted over near ones. Compare with
#   renderlab render configs/concave-torus.yaml render.visibility=zbuffer
image: {width: 256, height: 192, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0, 0.9, 3.4], target: [0, 0, 0], fov: 45}
materials:
  brass: {kd: [0.75, 0.55, 0.2], ks: 0.3, shininess: 24}
objects:
  - name: ring
    shape: {type: torus, major: 1.0, minor: 0.4, segments: 48, rings: 24}
    material: brass
    smooth: true
    transform: {rotate: {axis: [1, 0, 0], angle: -20}}
lights:
  - {type: ambient, intensity: 0.1}
  - {type: point, position: [2, 4, 3], intensity: 40}
render: {visibility: backface_only, shading: phong}
