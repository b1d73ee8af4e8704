"""Write the Utah teapot as a PLY: Martin Newell's 1975 Bezier patches (public domain).

``python configs/meshes/make_teapot.py [OUT.ply] [--steps N]`` evaluates each of the 32
bicubic patches (306 control points) on an N x N grid of quads (default 6), welds the
points the patches share, drops the triangles that collapse at the lid knob's and the
bottom's poles, and writes a binary little-endian PLY (default
``configs/meshes/teapot.ply``: 2256 triangles). The coordinates are Newell's own: z is up,
the spout points along +x, the bottom sits on z = 0, the rim is at z = 2.4. The teapot is
not closed: the lid is a separate shell above the rim, and the spout and handle pierce the
body without sharing its vertices, as in the original data.
"""

from __future__ import annotations

import argparse
import struct
from pathlib import Path

import numpy as np

__all__ = ["teapot_mesh", "write_ply", "PATCHES", "POINTS"]

#: The 32 patches: 16 control-point indices each (into :data:`POINTS`, from 0), four rows
#: of four; rim 0-3, body 4-11, handle 12-15, spout 16-19, lid 20-27, bottom 28-31.
PATCHES = np.array([[int(k) for k in row.split()] for row in """
0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15
3 16 17 18 7 19 20 21 11 22 23 24 15 25 26 27
18 28 29 30 21 31 32 33 24 34 35 36 27 37 38 39
30 40 41 0 33 42 43 4 36 44 45 8 39 46 47 12
12 13 14 15 48 49 50 51 52 53 54 55 56 57 58 59
15 25 26 27 51 60 61 62 55 63 64 65 59 66 67 68
27 37 38 39 62 69 70 71 65 72 73 74 68 75 76 77
39 46 47 12 71 78 79 48 74 80 81 52 77 82 83 56
56 57 58 59 84 85 86 87 88 89 90 91 92 93 94 95
59 66 67 68 87 96 97 98 91 99 100 101 95 102 103 104
68 75 76 77 98 105 106 107 101 108 109 110 104 111 112 113
77 82 83 56 107 114 115 84 110 116 117 88 113 118 119 92
120 121 122 123 124 125 126 127 128 129 130 131 132 133 134 135
123 136 137 120 127 138 139 124 131 140 141 128 135 142 143 132
132 133 134 135 144 145 146 147 148 149 150 151 68 152 153 154
135 142 143 132 147 155 156 144 151 157 158 148 154 159 160 68
161 162 163 164 165 166 167 168 169 170 171 172 173 174 175 176
164 177 178 161 168 179 180 165 172 181 182 169 176 183 184 173
173 174 175 176 185 186 187 188 189 190 191 192 193 194 195 196
176 183 184 173 188 197 198 185 192 199 200 189 196 201 202 193
203 203 203 203 206 207 208 209 210 210 210 210 211 212 213 214
203 203 203 203 209 216 217 218 210 210 210 210 214 219 220 221
203 203 203 203 218 223 224 225 210 210 210 210 221 226 227 228
203 203 203 203 225 229 230 206 210 210 210 210 228 231 232 211
211 212 213 214 233 234 235 236 237 238 239 240 241 242 243 244
214 219 220 221 236 245 246 247 240 248 249 250 244 251 252 253
221 226 227 228 247 254 255 256 250 257 258 259 253 260 261 262
228 231 232 211 256 263 264 233 259 265 266 237 262 267 268 241
269 269 269 269 278 279 280 281 274 275 276 277 270 271 272 273
269 269 269 269 281 288 289 290 277 285 286 287 273 282 283 284
269 269 269 269 290 297 298 299 287 294 295 296 284 291 292 293
269 269 269 269 299 304 305 278 296 302 303 274 293 300 301 270
""".strip().splitlines()], np.int64).reshape(32, 4, 4)

#: The 306 control points (x y z), 0-305.
POINTS = np.array([float(v) for v in """
1.4 0 2.4  1.4 -0.784 2.4  0.784 -1.4 2.4  0 -1.4 2.4
1.3375 0 2.53125  1.3375 -0.749 2.53125  0.749 -1.3375 2.53125  0 -1.3375 2.53125
1.4375 0 2.53125  1.4375 -0.805 2.53125  0.805 -1.4375 2.53125  0 -1.4375 2.53125
1.5 0 2.4  1.5 -0.84 2.4  0.84 -1.5 2.4  0 -1.5 2.4
-0.784 -1.4 2.4  -1.4 -0.784 2.4  -1.4 0 2.4  -0.749 -1.3375 2.53125
-1.3375 -0.749 2.53125  -1.3375 0 2.53125  -0.805 -1.4375 2.53125  -1.4375 -0.805 2.53125
-1.4375 0 2.53125  -0.84 -1.5 2.4  -1.5 -0.84 2.4  -1.5 0 2.4
-1.4 0.784 2.4  -0.784 1.4 2.4  0 1.4 2.4  -1.3375 0.749 2.53125
-0.749 1.3375 2.53125  0 1.3375 2.53125  -1.4375 0.805 2.53125  -0.805 1.4375 2.53125
0 1.4375 2.53125  -1.5 0.84 2.4  -0.84 1.5 2.4  0 1.5 2.4
0.784 1.4 2.4  1.4 0.784 2.4  0.749 1.3375 2.53125  1.3375 0.749 2.53125
0.805 1.4375 2.53125  1.4375 0.805 2.53125  0.84 1.5 2.4  1.5 0.84 2.4
1.75 0 1.875  1.75 -0.98 1.875  0.98 -1.75 1.875  0 -1.75 1.875
2 0 1.35  2 -1.12 1.35  1.12 -2 1.35  0 -2 1.35
2 0 0.9  2 -1.12 0.9  1.12 -2 0.9  0 -2 0.9
-0.98 -1.75 1.875  -1.75 -0.98 1.875  -1.75 0 1.875  -1.12 -2 1.35
-2 -1.12 1.35  -2 0 1.35  -1.12 -2 0.9  -2 -1.12 0.9
-2 0 0.9  -1.75 0.98 1.875  -0.98 1.75 1.875  0 1.75 1.875
-2 1.12 1.35  -1.12 2 1.35  0 2 1.35  -2 1.12 0.9
-1.12 2 0.9  0 2 0.9  0.98 1.75 1.875  1.75 0.98 1.875
1.12 2 1.35  2 1.12 1.35  1.12 2 0.9  2 1.12 0.9
2 0 0.45  2 -1.12 0.45  1.12 -2 0.45  0 -2 0.45
1.5 0 0.225  1.5 -0.84 0.225  0.84 -1.5 0.225  0 -1.5 0.225
1.5 0 0.15  1.5 -0.84 0.15  0.84 -1.5 0.15  0 -1.5 0.15
-1.12 -2 0.45  -2 -1.12 0.45  -2 0 0.45  -0.84 -1.5 0.225
-1.5 -0.84 0.225  -1.5 0 0.225  -0.84 -1.5 0.15  -1.5 -0.84 0.15
-1.5 0 0.15  -2 1.12 0.45  -1.12 2 0.45  0 2 0.45
-1.5 0.84 0.225  -0.84 1.5 0.225  0 1.5 0.225  -1.5 0.84 0.15
-0.84 1.5 0.15  0 1.5 0.15  1.12 2 0.45  2 1.12 0.45
0.84 1.5 0.225  1.5 0.84 0.225  0.84 1.5 0.15  1.5 0.84 0.15
-1.6 0 2.025  -1.6 -0.3 2.025  -1.5 -0.3 2.25  -1.5 0 2.25
-2.3 0 2.025  -2.3 -0.3 2.025  -2.5 -0.3 2.25  -2.5 0 2.25
-2.7 0 2.025  -2.7 -0.3 2.025  -3 -0.3 2.25  -3 0 2.25
-2.7 0 1.8  -2.7 -0.3 1.8  -3 -0.3 1.8  -3 0 1.8
-1.5 0.3 2.25  -1.6 0.3 2.025  -2.5 0.3 2.25  -2.3 0.3 2.025
-3 0.3 2.25  -2.7 0.3 2.025  -3 0.3 1.8  -2.7 0.3 1.8
-2.7 0 1.575  -2.7 -0.3 1.575  -3 -0.3 1.35  -3 0 1.35
-2.5 0 1.125  -2.5 -0.3 1.125  -2.65 -0.3 0.9375  -2.65 0 0.9375
-2 -0.3 0.9  -1.9 -0.3 0.6  -1.9 0 0.6  -3 0.3 1.35
-2.7 0.3 1.575  -2.65 0.3 0.9375  -2.5 0.3 1.125  -1.9 0.3 0.6
-2 0.3 0.9  1.7 0 1.425  1.7 -0.66 1.425  1.7 -0.66 0.6
1.7 0 0.6  2.6 0 1.425  2.6 -0.66 1.425  3.1 -0.66 0.825
3.1 0 0.825  2.3 0 2.1  2.3 -0.25 2.1  2.4 -0.25 2.025
2.4 0 2.025  2.7 0 2.4  2.7 -0.25 2.4  3.3 -0.25 2.4
3.3 0 2.4  1.7 0.66 0.6  1.7 0.66 1.425  3.1 0.66 0.825
2.6 0.66 1.425  2.4 0.25 2.025  2.3 0.25 2.1  3.3 0.25 2.4
2.7 0.25 2.4  2.8 0 2.475  2.8 -0.25 2.475  3.525 -0.25 2.49375
3.525 0 2.49375  2.9 0 2.475  2.9 -0.15 2.475  3.45 -0.15 2.5125
3.45 0 2.5125  2.8 0 2.4  2.8 -0.15 2.4  3.2 -0.15 2.4
3.2 0 2.4  3.525 0.25 2.49375  2.8 0.25 2.475  3.45 0.15 2.5125
2.9 0.15 2.475  3.2 0.15 2.4  2.8 0.15 2.4  0 0 3.15
0 -0.002 3.15  0.002 0 3.15  0.8 0 3.15  0.8 -0.45 3.15
0.45 -0.8 3.15  0 -0.8 3.15  0 0 2.85  0.2 0 2.7
0.2 -0.112 2.7  0.112 -0.2 2.7  0 -0.2 2.7  -0.002 0 3.15
-0.45 -0.8 3.15  -0.8 -0.45 3.15  -0.8 0 3.15  -0.112 -0.2 2.7
-0.2 -0.112 2.7  -0.2 0 2.7  0 0.002 3.15  -0.8 0.45 3.15
-0.45 0.8 3.15  0 0.8 3.15  -0.2 0.112 2.7  -0.112 0.2 2.7
0 0.2 2.7  0.45 0.8 3.15  0.8 0.45 3.15  0.112 0.2 2.7
0.2 0.112 2.7  0.4 0 2.55  0.4 -0.224 2.55  0.224 -0.4 2.55
0 -0.4 2.55  1.3 0 2.55  1.3 -0.728 2.55  0.728 -1.3 2.55
0 -1.3 2.55  1.3 0 2.4  1.3 -0.728 2.4  0.728 -1.3 2.4
0 -1.3 2.4  -0.224 -0.4 2.55  -0.4 -0.224 2.55  -0.4 0 2.55
-0.728 -1.3 2.55  -1.3 -0.728 2.55  -1.3 0 2.55  -0.728 -1.3 2.4
-1.3 -0.728 2.4  -1.3 0 2.4  -0.4 0.224 2.55  -0.224 0.4 2.55
0 0.4 2.55  -1.3 0.728 2.55  -0.728 1.3 2.55  0 1.3 2.55
-1.3 0.728 2.4  -0.728 1.3 2.4  0 1.3 2.4  0.224 0.4 2.55
0.4 0.224 2.55  0.728 1.3 2.55  1.3 0.728 2.55  0.728 1.3 2.4
1.3 0.728 2.4  0 0 0  1.5 0 0.15  1.5 0.84 0.15
0.84 1.5 0.15  0 1.5 0.15  1.5 0 0.075  1.5 0.84 0.075
0.84 1.5 0.075  0 1.5 0.075  1.425 0 0  1.425 0.798 0
0.798 1.425 0  0 1.425 0  -0.84 1.5 0.15  -1.5 0.84 0.15
-1.5 0 0.15  -0.84 1.5 0.075  -1.5 0.84 0.075  -1.5 0 0.075
-0.798 1.425 0  -1.425 0.798 0  -1.425 0 0  -1.5 -0.84 0.15
-0.84 -1.5 0.15  0 -1.5 0.15  -1.5 -0.84 0.075  -0.84 -1.5 0.075
0 -1.5 0.075  -1.425 -0.798 0  -0.798 -1.425 0  0 -1.425 0
0.84 -1.5 0.15  1.5 -0.84 0.15  0.84 -1.5 0.075  1.5 -0.84 0.075
0.798 -1.425 0  1.425 -0.798 0
""".split()]).reshape(-1, 3)


def _bernstein(t):
    """(k, 4) float64: the cubic Bernstein weights at each of the (k,) parameters ``t``."""
    s = 1.0 - t
    return np.stack([s ** 3, 3 * s * s * t, 3 * s * t * t, t ** 3], axis=1)


def teapot_mesh(steps: int = 6, weld: bool = True):
    """The teapot's triangles.

    Parameters
    ----------
    steps : int
        Quads along each side of a patch (``steps`` x ``steps`` quads, two triangles each).
    weld : bool
        Merge the points patches share (exactly equal after evaluation); False keeps each
        patch's own copies, as an STL would.

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
        Counter-clockwise seen from outside; no triangle of zero area (at the poles two of
        a quad's corners coincide: that quad keeps one triangle). 2256 triangles for 6 steps.
    """
    b = _bernstein(np.linspace(0.0, 1.0, steps + 1))
    grids = np.einsum("ui,vj,pijc->puvc", b, b, POINTS[PATCHES])     # (32, s+1, s+1, 3)
    vertices = grids.reshape(-1, 3)
    index = np.arange(len(vertices)).reshape(len(PATCHES), steps + 1, steps + 1)
    a, bb = index[:, :-1, :-1], index[:, 1:, :-1]
    c, d = index[:, 1:, 1:], index[:, :-1, 1:]
    # Newell's patches run clockwise seen from outside: (a, d, c) is counter-clockwise
    faces = np.concatenate([np.stack([a, d, c], -1).reshape(-1, 3),
                            np.stack([a, c, bb], -1).reshape(-1, 3)])
    if weld:
        _, first, inverse = np.unique(np.round(vertices, 9), axis=0, return_index=True,
                                      return_inverse=True)
        order = np.argsort(first)              # keep the vertices in evaluation order
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        vertices = vertices[first[order]]
        faces = rank[inverse.reshape(-1)][faces]
    corner = vertices[faces]
    area = np.linalg.norm(np.cross(corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]),
                          axis=1)
    return vertices, faces[area > 1e-12]


def write_ply(path, vertices, faces, comment: str = "") -> None:
    """Write ``vertices`` (n, 3) and triangle ``faces`` (m, 3) as a binary little-endian
    PLY (float32 coordinates, uint8 counts, int32 indices)."""
    head = ["ply", "format binary_little_endian 1.0"]
    head += [f"comment {line}" for line in comment.splitlines() if line]
    head += [f"element vertex {len(vertices)}", "property float x", "property float y",
             "property float z", f"element face {len(faces)}",
             "property list uchar int vertex_indices", "end_header"]
    rows = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    rows["n"], rows["i"] = 3, faces
    with open(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode("ascii"))
        fh.write(np.asarray(vertices, "<f4").tobytes())
        fh.write(rows.tobytes())


def main(argv=None) -> int:
    here = Path(__file__).resolve().parent
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=here / "teapot.ply")
    p.add_argument("--steps", type=int, default=6, help="quads along a patch's side (6)")
    args = p.parse_args(argv)
    if args.steps < 1:
        p.error(f"--steps {args.steps}: expected 1 or more")
    vertices, faces = teapot_mesh(args.steps)
    write_ply(args.out, vertices, faces,
              "Utah teapot: Martin Newell's 1975 Bezier patches (public domain)\n"
              f"made by configs/meshes/make_teapot.py --steps {args.steps}\nz is up")
    print(f"{args.out}: {len(faces)} triangles, {len(vertices)} vertices, "
          f"{args.out.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
