# Benchmark: high depth complexity - 50 large overlapping quads at different depths,
# slightly tilted so that neighbours interpenetrate (depth sort must split them).
image: {width: 1024, height: 1024}
camera: {type: perspective, origin: [0, 0, 8], target: [0, 0, 0], fov: 40}
materials:
  m0: {kd: [0.8, 0.3, 0.2]}
  m1: {kd: [0.2, 0.7, 0.3]}
  m2: {kd: [0.2, 0.3, 0.8]}
  m3: {kd: [0.8, 0.8, 0.2]}
  m4: {kd: [0.6, 0.3, 0.7]}
objects:
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 2.41}], translate: [-0.211, -0.419, -3.000]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -2.15}], translate: [-0.513, 0.043, -2.878]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -7.40}], translate: [-0.530, 0.009, -2.755]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -6.55}], translate: [-0.080, -0.516, -2.633]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -6.02}], translate: [-0.091, 0.392, -2.510]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 7.16}], translate: [-0.332, 0.153, -2.388]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 7.62}], translate: [0.093, -0.124, -2.265]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -3.37}], translate: [-0.544, 0.430, -2.143]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -3.06}], translate: [-0.427, -0.459, -2.020]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 1.31}], translate: [0.379, -0.383, -1.898]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 0.76}], translate: [0.167, -0.153, -1.776]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -4.70}], translate: [-0.525, -0.528, -1.653]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -2.97}], translate: [0.216, -0.087, -1.531]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -3.20}], translate: [0.103, -0.056, -1.408]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -4.09}], translate: [0.353, 0.239, -1.286]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 6.00}], translate: [0.089, 0.030, -1.163]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 7.68}], translate: [0.275, -0.254, -1.041]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 4.11}], translate: [-0.458, -0.098, -0.918]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -7.37}], translate: [-0.418, -0.013, -0.796]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 1.17}], translate: [0.202, 0.317, -0.673]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 3.12}], translate: [0.451, -0.224, -0.551]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -0.70}], translate: [0.113, 0.096, -0.429]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -0.41}], translate: [0.408, 0.534, -0.306]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 3.22}], translate: [0.197, -0.527, -0.184]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 5.15}], translate: [0.177, 0.592, -0.061]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 2.70}], translate: [-0.258, -0.137, 0.061]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -5.31}], translate: [-0.573, -0.046, 0.184]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 4.29}], translate: [-0.459, -0.529, 0.306]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -1.74}], translate: [-0.445, -0.303, 0.429]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -0.81}], translate: [0.446, -0.503, 0.551]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 5.11}], translate: [0.059, 0.460, 0.673]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -1.36}], translate: [0.437, -0.266, 0.796]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 7.32}], translate: [-0.169, 0.461, 0.918]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -4.29}], translate: [-0.419, -0.389, 1.041]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 1.43}], translate: [-0.320, -0.018, 1.163]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -1.30}], translate: [-0.285, -0.595, 1.286]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 7.25}], translate: [-0.157, 0.080, 1.408]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 1.88}], translate: [0.229, 0.019, 1.531]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 6.39}], translate: [0.211, -0.535, 1.653]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 4.77}], translate: [0.336, 0.449, 1.776]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -6.34}], translate: [-0.129, -0.121, 1.898]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -6.92}], translate: [0.161, -0.525, 2.020]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -2.56}], translate: [-0.349, -0.405, 2.143]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -5.58}], translate: [-0.537, -0.600, 2.265]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -7.59}], translate: [-0.478, -0.164, 2.388]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m0, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -5.62}], translate: [0.449, 0.137, 2.510]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m1, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -2.17}], translate: [-0.297, -0.183, 2.633]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m2, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: 7.89}], translate: [-0.453, 0.419, 2.755]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m3, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -6.63}], translate: [-0.041, -0.019, 2.878]}}
  - {shape: {type: plane, size: [3.2, 3.2]}, material: m4, transform: {rotate: [{axis: [1, 0, 0], angle: 90}, {axis: [0, 1, 0], angle: -3.76}], translate: [-0.477, -0.189, 3.000]}}
lights:
  - {type: ambient, intensity: 0.2}
  - {type: directional, direction: [0.2, -0.3, -1], intensity: 0.8}
render: {visibility: zbuffer, shading: flat, backface_culling: off}
