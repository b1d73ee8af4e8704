# A print proof (section 5.3): cyan, magenta and yellow balls and a blue block on white
# paper, written as an 8-bit CMYK TIFF (image.tif) with one separation per ink
# (ink_c.png ... ink_k.png, ink as darkness on white) beside the sRGB PNG. The inks come
# from the sRGB-encoded values with colour-science (RGB -> CMY -> CMYK): the white paper
# takes no ink, shadowed sides take black (K), the blue block is cyan plus magenta.
image: {width: 240, height: 160, background: [1.0, 1.0, 1.0]}
camera: {type: perspective, origin: [0, 2.2, 6.5], target: [0, 0.5, 0], fov: 30}
materials:
  cyan: {kd: [0.05, 0.7, 0.8], ks: 0.3, shininess: 50}
  magenta: {kd: [0.8, 0.05, 0.6], ks: 0.3, shininess: 50}
  yellow: {kd: [0.85, 0.75, 0.05], ks: 0.3, shininess: 50}
  blue: {kd: [0.05, 0.1, 0.9]}
  paper: {kd: 0.9}
objects:
  - {name: cyan, shape: {type: sphere, subdivisions: 3}, material: cyan, smooth: true, transform: {scale: 0.6, translate: [-1.5, 0.6, 0]}}
  - {name: magenta, shape: {type: sphere, subdivisions: 3}, material: magenta, smooth: true, transform: {scale: 0.6, translate: [0, 0.6, -0.4]}}
  - {name: yellow, shape: {type: sphere, subdivisions: 3}, material: yellow, smooth: true, transform: {scale: 0.6, translate: [1.5, 0.6, 0]}}
  - {name: block, shape: {type: cube}, material: blue, transform: {scale: 0.3, translate: [0.75, 0.3, 1.9]}}
  - {name: paper, shape: {type: plane, size: [7, 5]}, material: paper}
lights:
  - {type: ambient, intensity: 0.2}
  - {type: directional, direction: [-0.5, -1, -0.6], intensity: 0.9}
render: {visibility: zbuffer, shading: phong}
output: {formats: [png, tiff_cmyk], color_model: cmyk}
