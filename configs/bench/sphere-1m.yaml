# Benchmark: 1024x1024, one point light, per-pixel Phong, smooth icosphere of 1,310,720 triangles.
image: {width: 1024, height: 1024}
camera: {type: perspective, origin: [0, 0, 3.2], target: [0, 0, 0], fov: 45}
materials:
  grey: {kd: 0.7, ks: 0.3, shininess: 32}
objects:
  - {name: sphere, shape: {type: sphere, subdivisions: 8}, material: grey, smooth: true}
lights:
  - {type: ambient, intensity: 0.05}
  - {type: point, position: [2, 3, 4], intensity: 25}
render: {visibility: zbuffer, shading: phong}
