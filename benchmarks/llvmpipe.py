"""The same scene through Mesa's llvmpipe (OpenGL via moderngl, standalone EGL context).

Renders renderlab's built geometry (vertices, faces, vertex normals) with renderlab's camera
(its view and projection matrices), a framebuffer of the same size, depth test and back-face
culling on, and a per-pixel Phong fragment shader with renderlab's illumination model::

    I = Ia*Ka + sum_point fatt * IL * c * (Kd*max(N.L, 0) + Ks*max(R.V, 0)^n)
              + sum_dir          IL *     (Kd*max(N.L, 0) + Ks*max(R.V, 0)^n)

with ``fatt = 1 / (a0 + a1 d + a2 d^2)``, spec 0 where N.L <= 0 and ``x^0 = 1``.
Timed: clear + draw + ``ctx.finish()``, the median of ``repeat`` after a warm-up draw.

Needs the optional ``bench`` extra (``pip install renderlab[bench]``: moderngl) and Mesa's
EGL (Debian: ``libegl-mesa0 libegl1``). :func:`open_llvmpipe` raises
:class:`LlvmpipeUnavailable` with the reason when either is missing or when the context is
not llvmpipe (a GPU driver would not be the comparison the benchmark states).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

__all__ = ["LlvmpipeScene", "LlvmpipeUnavailable", "measure", "open_llvmpipe"]

#: Point / directional lights the shader takes (uniform arrays).
MAX_POINT, MAX_DIR = 16, 8

_VS = """
#version 330
uniform mat4 clip;
in vec3 in_pos;
in vec3 in_nrm;
out vec3 v_pos;
out vec3 v_nrm;
void main() {
    v_pos = in_pos;
    v_nrm = in_nrm;
    gl_Position = clip * vec4(in_pos, 1.0);
}
"""

_FS = f"""
#version 330
#define MAX_POINT {MAX_POINT}
#define MAX_DIR {MAX_DIR}
uniform vec3 eye;
uniform bool perspective;
uniform vec3 forward;
uniform vec3 Ia;
uniform vec3 Ka;
uniform vec3 Kd;
uniform vec3 Ks;
uniform float shininess;
uniform int n_point;
uniform vec3 lp_pos[MAX_POINT];
uniform vec3 lp_int[MAX_POINT];
uniform vec3 lp_att[MAX_POINT];
uniform vec3 lp_nrm[MAX_POINT];
uniform int n_dir;
uniform vec3 ld_dir[MAX_DIR];
uniform vec3 ld_int[MAX_DIR];
in vec3 v_pos;
in vec3 v_nrm;
out vec4 f_color;

float spec_term(vec3 N, vec3 L, vec3 V, float nl) {{
    vec3 R = 2.0 * nl * N - L;
    float rv = max(dot(R, V), 0.0);
    return shininess == 0.0 ? 1.0 : pow(rv, shininess);
}}

void main() {{
    vec3 N = normalize(v_nrm);
    vec3 V = perspective ? normalize(eye - v_pos) : -forward;
    vec3 D = vec3(0.0);
    vec3 S = vec3(0.0);
    for (int i = 0; i < n_point; ++i) {{
        vec3 Lv = lp_pos[i] - v_pos;
        float d = length(Lv);
        if (d <= 0.0) continue;
        vec3 L = Lv / d;
        float nl = dot(N, L);
        if (nl <= 0.0) continue;
        float fatt = 1.0 / (lp_att[i].x + lp_att[i].y * d + lp_att[i].z * d * d);
        float c = (lp_nrm[i] == vec3(0.0)) ? 1.0 : max(0.0, dot(lp_nrm[i], -L));
        vec3 w = fatt * c * lp_int[i];
        D += w * nl;
        S += w * spec_term(N, L, V, nl);
    }}
    for (int i = 0; i < n_dir; ++i) {{
        vec3 L = -ld_dir[i];
        float nl = dot(N, L);
        if (nl <= 0.0) continue;
        D += ld_int[i] * nl;
        S += ld_int[i] * spec_term(N, L, V, nl);
    }}
    f_color = vec4(Ia * Ka + Kd * D + Ks * S, 1.0);
}}
"""


class LlvmpipeUnavailable(RuntimeError):
    """llvmpipe cannot be used here; ``str()`` is the reason."""


def _context():
    try:
        import moderngl
    except ImportError as e:
        raise LlvmpipeUnavailable(f"moderngl is not installed ({e}); "
                                  f"pip install 'renderlab[bench]'") from None
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as e:  # noqa: BLE001 - glcontext raises bare Exception for no libEGL
        raise LlvmpipeUnavailable(f"no EGL context ({type(e).__name__}: {e}); "
                                  f"Debian: apt-get install libegl-mesa0 libegl1") from None
    renderer = ctx.info.get("GL_RENDERER", "?")
    if "llvmpipe" not in renderer.lower():
        ctx.release()
        raise LlvmpipeUnavailable(f"the EGL context is {renderer!r}, not llvmpipe "
                                  f"(set LIBGL_ALWAYS_SOFTWARE=1 to force it)")
    return ctx, renderer


class LlvmpipeScene:
    """One scene uploaded to an llvmpipe context; :meth:`time_frame` draws it once.

    Parameters
    ----------
    geometry : renderlab.scene.geometry.Geometry
        ``vertices`` (nv, 3), ``normals`` (nv, 3) vertex normals, ``faces`` (nf, 3).
    camera : renderlab.scene.camera.CameraModel
    materials : renderlab.scene.lights.MaterialTable
        Exactly one material must be used by the faces (the benchmark scenes).
    lights : renderlab.scene.lights.LightTable
    """

    def __init__(self, geometry, camera, materials, lights):
        self.ctx, self.renderer = _context()
        ctx = self.ctx
        v = np.ascontiguousarray(geometry.vertices, np.float32)
        n = np.ascontiguousarray(geometry.normals, np.float32)
        f = np.ascontiguousarray(geometry.faces, np.int32)
        used = np.unique(np.asarray(geometry.face_material))
        if len(used) != 1:
            raise LlvmpipeUnavailable(f"the llvmpipe shader takes one material; the scene's "
                                      f"faces use {len(used)}")
        if lights.n_point > MAX_POINT or lights.n_directional > MAX_DIR:
            raise LlvmpipeUnavailable(f"the llvmpipe shader takes up to {MAX_POINT} point "
                                      f"and {MAX_DIR} directional lights")
        m = int(used[0])
        # which winding is front: the stored face normals point outwards (the lit side)
        e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
        ccw = float(np.sum(np.cross(e1, e2) * np.asarray(geometry.face_normals))) >= 0

        self.prog = prog = ctx.program(vertex_shader=_VS, fragment_shader=_FS)
        prog["clip"].write(camera.clip_matrix().T.astype("f4").tobytes())  # column-major
        prog["eye"].value = tuple(map(float, camera.eye))
        prog["perspective"].value = bool(camera.perspective)
        prog["forward"].value = tuple(map(float, camera.forward))
        prog["Ia"].value = tuple(map(float, lights.ambient))
        for name, arr in (("Ka", materials.ka), ("Kd", materials.kd), ("Ks", materials.ks)):
            prog[name].value = tuple(map(float, np.asarray(arr)[m]))
        prog["shininess"].value = float(np.asarray(materials.shininess)[m])

        def arr(name, a, size):
            a = np.zeros((size, 3), np.float32) if len(a) == 0 else a
            a = np.concatenate([np.asarray(a, np.float32).reshape(-1, 3),
                                np.zeros((size - len(a), 3), np.float32)])
            if name in prog:
                prog[name].write(a.tobytes())

        prog["n_point"].value = lights.n_point
        for name, a in (("lp_pos", lights.point_position), ("lp_int", lights.point_intensity),
                        ("lp_att", lights.point_attenuation), ("lp_nrm", lights.point_normal)):
            arr(name, a, MAX_POINT)
        prog["n_dir"].value = lights.n_directional
        for name, a in (("ld_dir", lights.dir_direction), ("ld_int", lights.dir_intensity)):
            arr(name, a, MAX_DIR)

        vbo = ctx.buffer(np.concatenate([v, n], axis=1).tobytes())
        ibo = ctx.buffer(f.tobytes())
        self.vao = ctx.vertex_array(prog, [(vbo, "3f 3f", "in_pos", "in_nrm")],
                                    index_buffer=ibo, index_element_size=4)
        self.size = (camera.width, camera.height)
        self.color = ctx.renderbuffer(self.size, components=4, dtype="f4")
        self.depth = ctx.depth_renderbuffer(self.size)
        self.fbo = ctx.framebuffer(color_attachments=[self.color], depth_attachment=self.depth)
        self.fbo.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.enable(ctx.DEPTH_TEST | ctx.CULL_FACE)
        ctx.cull_face = "back"
        ctx.front_face = "ccw" if ccw else "cw"
        self.n_faces = len(f)

    def time_frame(self) -> float:
        """Seconds for one clear + draw + finish."""
        ctx = self.ctx
        t0 = time.perf_counter()
        self.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.vao.render()
        ctx.finish()
        return time.perf_counter() - t0

    def covered_pixels(self) -> int:
        """Pixels the last draw covered (alpha 1; cleared to 0)."""
        raw = self.fbo.read(components=4, dtype="f4")
        rgba = np.frombuffer(raw, np.float32).reshape(self.size[1], self.size[0], 4)
        return int(np.count_nonzero(rgba[..., 3] > 0.5))

    def image(self) -> np.ndarray:
        """(h, w, 3) float32 of the last draw, row 0 at the top (as renderlab's)."""
        raw = self.fbo.read(components=4, dtype="f4")
        rgba = np.frombuffer(raw, np.float32).reshape(self.size[1], self.size[0], 4)
        return rgba[::-1, :, :3].copy()

    def measure(self, repeat: int) -> tuple[float, int, str]:
        """(median ms of ``repeat`` frames after a warm-up, covered pixels, renderer)."""
        self.time_frame()
        ms = 1e3 * statistics.median(self.time_frame() for _ in range(repeat))
        return ms, self.covered_pixels(), self.renderer

    def release(self) -> None:
        self.ctx.release()


def open_llvmpipe(geometry, camera, materials, lights) -> LlvmpipeScene:
    """An :class:`LlvmpipeScene`; raises :class:`LlvmpipeUnavailable` with the reason."""
    return LlvmpipeScene(geometry, camera, materials, lights)


def measure(geometry, camera, materials, lights, repeat: int = 7):
    """(ms, covered_pixels, renderer) of the scene through llvmpipe, or raises
    :class:`LlvmpipeUnavailable` with the reason."""
    s = open_llvmpipe(geometry, camera, materials, lights)
    try:
        return s.measure(repeat)
    finally:
        s.release()
