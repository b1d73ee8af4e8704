"""The same scene through Mesa's llvmpipe (OpenGL via moderngl, standalone EGL context).

Renders renderlab's built geometry (vertices, faces, vertex normals) with renderlab's camera
(its view and projection matrices), a framebuffer of the same size, depth test and back-face
culling on, and a per-pixel Phong fragment shader written for the scene as a GL programmer
writes it (:func:`fragment_shader`: its lights, material and eye compiled in as constants)
with renderlab's illumination model::

    I = Ia*Ka + sum_point fatt * IL * c * (Kd*max(N.L, 0) + Ks*max(R.V, 0)^n)
              + sum_dir          IL *     (Kd*max(N.L, 0) + Ks*max(R.V, 0)^n)

with ``fatt = 1 / (a0 + a1 d + a2 d^2)``, spec 0 where N.L <= 0 and ``x^0 = 1``.
Drawn into an RGBA8 colour buffer (what an 8-bit PNG needs) and into an RGBA32F one (what a
float EXR needs): :data:`TARGETS`. Timed: clear + draw + ``ctx.finish()``.

Needs the optional ``bench`` extra (``pip install renderlab[bench]``: moderngl) and Mesa's
EGL (Debian: ``libegl-mesa0 libegl1``). :func:`open_llvmpipe` raises
:class:`LlvmpipeUnavailable` with the reason when either is missing or when the context is
not llvmpipe (a GPU driver would not be the comparison the benchmark states).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

__all__ = ["LlvmpipeScene", "LlvmpipeUnavailable", "TARGETS", "fragment_shader", "open_llvmpipe",
           "release_all"]

#: Colour targets: what an 8-bit PNG needs, and what a float EXR needs.
TARGETS = {"rgba8": "f1", "rgba32f": "f4"}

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


def _num(x) -> str:
    """A GLSL float literal of ``x``, exact to float32."""
    text = f"{float(x):.9g}"
    return text if any(c in text for c in ".en") else text + ".0"


def _vec(a) -> str:
    return "vec3({})".format(", ".join(_num(x) for x in np.ravel(a)))


def _attenuation(a0: float, a1: float, a2: float) -> str:
    """1 / (a0 + a1 d + a2 d^2) with its zero terms left out ("" where it is 1)."""
    if (a0, a1, a2) == (1.0, 0.0, 0.0):
        return ""
    terms = [t for t, c in ((_num(a0), a0),
                            ("d" if a1 == 1.0 else f"{_num(a1)} * d", a1),
                            ("d * d" if a2 == 1.0 else f"{_num(a2)} * d * d", a2)) if c != 0.0]
    return f"(1.0 / ({' + '.join(terms)}))"


def _spec(shininess: float) -> str:
    """GLSL for the specular power of ``rv`` (x^0 = 1, as renderlab's model)."""
    return "1.0" if shininess == 0.0 else f"pow(rv, {_num(shininess)})"


def fragment_shader(camera, materials, m: int, lights) -> str:
    """The fragment shader a GL programmer writes for this scene: every light, the
    material and the eye compiled in as constants, one block per light, no loops and no
    uniforms, terms that are zero left out (no specular for ks = 0, no attenuation
    polynomial where it is 1, no emitter cosine for isotropic lights).

    Parameters
    ----------
    camera : CameraModel
    materials : MaterialTable
    m : int
        The material index the faces use.
    lights : LightTable

    Returns
    -------
    str
        GLSL 330 source.
    """
    ka, kd, ks = (np.asarray(t, np.float64)[m] for t in (materials.ka, materials.kd,
                                                          materials.ks))
    shin = float(np.asarray(materials.shininess)[m])
    specular = bool(np.any(ks != 0.0))
    view = (f"normalize({_vec(camera.eye)} - v_pos)" if camera.perspective
            else f"-{_vec(camera.forward)}")
    body = []

    def lit(weight: str, intensity) -> None:
        w = f"{weight} * {_vec(intensity)}" if weight else _vec(intensity)
        body.append(f"        vec3 w = {w};")
        body.append("        D += w * nl;")
        if specular:
            body.append("        vec3 R = 2.0 * nl * N - L; float rv = max(dot(R, V), 0.0);")
            body.append(f"        S += w * {_spec(shin)};")

    for p, il, att, nrm in zip(lights.point_position, lights.point_intensity,
                               lights.point_attenuation, lights.point_normal):
        # a light on the surface itself lights nothing there, as renderlab's model
        body.append(f"    {{ vec3 Lv = {_vec(p)} - v_pos; float d = length(Lv);"
                    f" vec3 L = Lv / max(d, 1e-30); float nl = d > 0.0 ? dot(N, L) : 0.0;")
        body.append("      if (nl > 0.0) {")
        weight = _attenuation(*(float(x) for x in att))
        if np.any(np.asarray(nrm) != 0.0):
            cos = f"max(0.0, dot({_vec(nrm)}, -L))"
            weight = f"{weight} * {cos}" if weight else cos
        lit(weight, il)
        body.append("    } }")
    for direction, il in zip(lights.dir_direction, lights.dir_intensity):
        body.append(f"    {{ vec3 L = -{_vec(direction)}; float nl = dot(N, L);")
        body.append("      if (nl > 0.0) {")
        lit("", il)
        body.append("    } }")
    ambient = np.asarray(lights.ambient, np.float64) * ka
    out = f"{_vec(ambient)} + {_vec(kd)} * D" + (f" + {_vec(ks)} * S" if specular else "")
    lines = ["#version 330", "in vec3 v_pos;", "in vec3 v_nrm;", "out vec4 f_color;",
             "void main() {", "    vec3 N = normalize(v_nrm);",
             f"    vec3 V = {view};" if specular else "",
             "    vec3 D = vec3(0.0);", "    vec3 S = vec3(0.0);", *body,
             f"    f_color = vec4({out}, 1.0);", "}"]
    return "\n".join(line for line in lines if line) + "\n"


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
    target : "rgba8" or "rgba32f"
        The colour buffer (:data:`TARGETS`).
    ctx : moderngl.Context, optional
        A context to share (two targets of one scene); made here when None and released
        by :meth:`release`.
    """

    def __init__(self, geometry, camera, materials, lights, target="rgba8", ctx=None):
        if target not in TARGETS:
            raise ValueError(f"target {target!r}: one of {', '.join(TARGETS)}")
        self.owns = ctx is None
        self.ctx, self.renderer = _context() if ctx is None else (ctx, ctx.info.get(
            "GL_RENDERER", "?"))
        self.target = target
        ctx = self.ctx
        v = np.ascontiguousarray(geometry.vertices, np.float32)
        n = np.ascontiguousarray(geometry.normals, np.float32)
        f = np.ascontiguousarray(geometry.faces, np.int32)
        used = np.unique(np.asarray(geometry.face_material))
        if len(used) != 1:
            raise LlvmpipeUnavailable(f"the llvmpipe shader takes one material; the scene's "
                                      f"faces use {len(used)}")
        if getattr(lights, "n_area", 0):
            raise LlvmpipeUnavailable("the llvmpipe shader has no exact area lights (Lambert's "
                                      "formula); give the area lights sampling: grid")
        # which winding is front: the stored face normals point outwards (the lit side)
        e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
        ccw = float(np.sum(np.cross(e1, e2) * np.asarray(geometry.face_normals))) >= 0

        self.shader = fragment_shader(camera, materials, int(used[0]), lights)
        self.prog = prog = ctx.program(vertex_shader=_VS, fragment_shader=self.shader)
        prog["clip"].write(camera.clip_matrix().T.astype("f4").tobytes())  # column-major
        vbo = ctx.buffer(np.concatenate([v, n], axis=1).tobytes())
        ibo = ctx.buffer(f.tobytes())
        self.vao = ctx.vertex_array(prog, [(vbo, "3f 3f", "in_pos", "in_nrm")],
                                    index_buffer=ibo, index_element_size=4)
        self.size = (camera.width, camera.height)
        self.color = ctx.renderbuffer(self.size, components=4, dtype=TARGETS[target])
        self.depth = ctx.depth_renderbuffer(self.size)
        self.fbo = ctx.framebuffer(color_attachments=[self.color], depth_attachment=self.depth)
        self.ccw = ccw
        self.n_faces = len(f)

    def _bind(self):
        ctx = self.ctx
        self.fbo.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.enable(ctx.DEPTH_TEST | ctx.CULL_FACE)
        ctx.cull_face = "back"
        ctx.front_face = "ccw" if self.ccw else "cw"

    def time_frame(self) -> float:
        """Seconds for one clear + draw + finish."""
        ctx = self.ctx
        self._bind()
        t0 = time.perf_counter()
        self.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.vao.render()
        ctx.finish()
        return time.perf_counter() - t0

    def _rgba(self) -> np.ndarray:
        """(h, w, 4) float32 of the last draw, row 0 at the top (as renderlab's)."""
        raw = self.fbo.read(components=4, dtype="f4")
        return np.frombuffer(raw, np.float32).reshape(self.size[1], self.size[0], 4)[::-1]

    def covered_pixels(self) -> int:
        """Pixels the last draw covered (alpha 1; cleared to 0)."""
        return int(np.count_nonzero(self._rgba()[..., 3] > 0.5))

    def coverage(self) -> np.ndarray:
        """(h, w) bool: the pixels the last draw covered."""
        return self._rgba()[..., 3] > 0.5

    def image(self) -> np.ndarray:
        """(h, w, 3) float32 of the last draw, row 0 at the top (as renderlab's)."""
        return self._rgba()[..., :3].copy()

    def measure(self, repeat: int) -> tuple[float, int, str]:
        """(median ms of ``repeat`` frames after a warm-up, covered pixels, renderer)."""
        self.time_frame()
        ms = 1e3 * statistics.median(self.time_frame() for _ in range(repeat))
        return ms, self.covered_pixels(), self.renderer

    def release(self) -> None:
        for obj in (self.vao, self.prog, self.fbo, self.color, self.depth):
            obj.release()
        if self.owns:
            self.ctx.release()


def open_llvmpipe(geometry, camera, materials, lights, targets=tuple(TARGETS)) -> dict:
    """``{target: LlvmpipeScene}`` for each of ``targets``, in one context; raises
    :class:`LlvmpipeUnavailable` with the reason."""
    import moderngl

    made: dict = {}
    try:
        for t in targets:
            ctx = next(iter(made.values())).ctx if made else None
            made[t] = LlvmpipeScene(geometry, camera, materials, lights, t, ctx=ctx)
    except moderngl.Error as e:
        release_all(made)
        raise LlvmpipeUnavailable(f"llvmpipe refused the scene's shader or buffers ({e})") \
            from None
    except BaseException:
        release_all(made)
        raise
    return made


def release_all(scenes: dict) -> None:
    """Release what :func:`open_llvmpipe` made (the shared context last)."""
    for s in reversed(list(scenes.values())):
        s.release()
