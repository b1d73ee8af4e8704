# The course's back-face numerical: observer at P(5, 5, 5) looking at the tetrahedron
# O A E D with A(1,0,0), E(0,1,0), D(0,0,1). Face AED has N = AE x AD = (1, 1, 1) and
# V.N = -14 < 0: visible. The three faces on the coordinate planes point away: culled.
image: {width: 160, height: 160, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [5, 5, 5], target: [0.25, 0.25, 0.25], fov: 14}
materials:
  chalk: {kd: [0.8, 0.75, 0.6], ka: [0.8, 0.75, 0.6]}
objects:
  - name: tetrahedron
    shape:
      type: polygons
      vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]   # O, A, E, D
      faces: [[1, 2, 3], [0, 2, 1], [0, 3, 2], [0, 1, 3]]       # AED, OEA, ODE, OAD
    material: chalk
lights:
  - {type: ambient, intensity: 0.15}
  - {type: directional, direction: [-1, -2, -1.5], intensity: 0.9}
render: {visibility: zbuffer, backface_culling: on, shading: flat}
