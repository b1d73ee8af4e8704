# Several coloured lights: red, green and blue point sources and a dim parallel source.
# Where the pools of light overlap their colours add (RGB is additive).
image: {width: 320, height: 240, background: [0.0, 0.0, 0.0]}
camera: {type: perspective, origin: [0, 3.5, 6], target: [0, 0.3, 0], fov: 45}
materials:
  white: {kd: 0.8, ks: 0.2, shininess: 60}
  floor: {kd: 0.7}
objects:
  - {name: ball, shape: {type: sphere, subdivisions: 4}, material: white, smooth: true, transform: {translate: [0, 0.8, 0], scale: 0.8}}
  - {name: post, shape: {type: cylinder, segments: 32}, material: white, smooth: true, transform: {scale: [0.3, 0.6, 0.3], translate: [1.6, 0.6, -0.5]}}
  - {name: cone, shape: {type: cone, segments: 32}, material: white, smooth: true, transform: {scale: [0.4, 0.5, 0.4], translate: [-1.6, 0.5, -0.3]}}
  - {name: ground, shape: {type: plane, size: [8, 8]}, material: floor}
lights:
  - {type: ambient, intensity: 0.05}
  - {type: point, position: [-2, 2, 1], intensity: [6, 0, 0]}
  - {type: point, position: [2, 2, 1], intensity: [0, 6, 0]}
  - {type: point, position: [0, 2, -2], intensity: [0, 0, 6]}
  - {type: directional, direction: [0, -1, -1], intensity: 0.15}
render: {visibility: zbuffer, shading: phong, specular: blinn}
