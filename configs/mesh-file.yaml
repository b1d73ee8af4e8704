# A mesh from a file (OBJ here; PLY, STL and glTF load the same way), path relative to
# this file, on a floor plane.
image: {width: 256, height: 192, background: [0.05, 0.05, 0.07]}
camera: {type: perspective, origin: [3.5, 2.5, 4.5], target: [0, 0.6, 0], fov: 40}
materials:
  walls: {kd: [0.85, 0.8, 0.7]}
  floor: {kd: 0.4}
objects:
  - name: house
    shape: {type: mesh, path: meshes/house.obj}
    material: walls
  - name: ground
    shape: {type: plane, size: [6, 6]}
    material: floor
lights:
  - {type: ambient, intensity: 0.12}
  - {type: directional, direction: [-0.4, -1, -0.7], intensity: 0.8}
  - {type: point, position: [2, 3, 2], intensity: 6, attenuation: [1, 0, 0.5]}
render: {visibility: zbuffer, shading: flat}
