# One smooth sphere three times, under flat, Gouraud and Phong shading side by side
# (per-object `shading` overrides render.shading). Note the faceting, the Gouraud
# highlight's shape and the Phong highlight.
image: {width: 480, height: 180, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0, 0.6, 7], target: [0, 0, 0], fov: 36}
materials:
  red: {kd: [0.7, 0.12, 0.1], ks: 0.5, shininess: 40}
objects:
  - {name: flat, shape: {type: sphere, subdivisions: 2}, material: red, smooth: true, shading: flat, transform: {translate: [-2.3, 0, 0]}}
  - {name: gouraud, shape: {type: sphere, subdivisions: 2}, material: red, smooth: true, shading: gouraud}
  - {name: phong, shape: {type: sphere, subdivisions: 2}, material: red, smooth: true, shading: phong, transform: {translate: [2.3, 0, 0]}}
lights:
  - {type: ambient, intensity: 0.08}
  - {type: point, position: [3, 4, 6], intensity: 60}
render: {visibility: zbuffer, shading: phong}
