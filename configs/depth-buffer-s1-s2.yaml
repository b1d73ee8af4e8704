# Two overlapping surfaces S1 and S2 for the depth buffer: S1 (red) is nearer the eye, so
# it shows in the overlap whatever order they are drawn in. Orthographic, looking down -z.
image: {width: 200, height: 150, background: [0.0, 0.0, 0.0]}
camera: {type: orthographic, origin: [0, 0, 10], target: [0, 0, 0], height: 3}
materials:
  s1: {kd: [0.9, 0.2, 0.2]}
  s2: {kd: [0.2, 0.4, 0.9]}
objects:
  - name: S2
    shape: {type: polygons, vertices: [[-0.5, -1, -1], [1.5, -1, -1], [1.5, 1, -1], [-0.5, 1, -1]], faces: [[0, 1, 2, 3]]}
    material: s2
  - name: S1
    shape: {type: polygons, vertices: [[-1.5, -0.8, 1], [0.5, -0.8, 1], [0.5, 0.8, 1], [-1.5, 0.8, 1]], faces: [[0, 1, 2, 3]]}
    material: s1
lights:
  - {type: ambient, intensity: 0.2}
  - {type: directional, direction: [0, 0, -1], intensity: 0.8}
render: {visibility: zbuffer, shading: flat}
