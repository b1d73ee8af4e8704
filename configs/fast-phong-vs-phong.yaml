# One smooth sphere twice: fast Phong on the left (Bishop and Weimer: N = Ax + By + C over
# each triangle in screen space, the diffuse ratio evaluated incrementally along the scan
# line, the specular term a second-order Taylor expansion), exact Phong on the right
# (per-object `shading` overrides render.shading). At subdivision 2 the highlights differ
# by a few hundredths; benchmarks/fast_phong.py tabulates error and time by subdivision.
image: {width: 400, height: 200, background: [0.02, 0.02, 0.03]}
camera: {type: perspective, origin: [0, 0.6, 6], target: [0, 0, 0], fov: 36}
materials:
  red: {kd: [0.7, 0.12, 0.1], ks: 0.5, shininess: 40}
objects:
  - {name: fast_phong, shape: {type: sphere, subdivisions: 2}, material: red, smooth: true, shading: fast_phong, transform: {translate: [-1.2, 0, 0]}}
  - {name: phong, shape: {type: sphere, subdivisions: 2}, material: red, smooth: true, shading: phong, transform: {translate: [1.2, 0, 0]}}
lights:
  - {type: ambient, intensity: 0.08}
  - {type: point, position: [3, 4, 6], intensity: 60}
render: {visibility: zbuffer, shading: phong}
expect: {max_rmse: 0.006, max_visibility_mismatch: 0.001}
