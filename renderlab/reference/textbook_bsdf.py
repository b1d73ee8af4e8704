"""The course's reflection model as a Mitsuba BSDF (``type: renderlab_textbook``).

``eval`` returns f * cos in Mitsuba's units::

    kd / pi * max(N.L, 0)  +  ks / pi * spec,   spec = max(R.V, 0)^n  (phong)
                                                     = max(N.H, 0)^n  (blinn)

with spec = 0 where N.L <= 0. With Mitsuba lights carrying pi times the course's intensity
(``convert.py``), the pi cancels and a render gives the course's ``kd IL N.L + ks IL spec``.
Lighting is two-sided as in renderlab: where the viewer sees the back of the geometric
surface (``si.n . wi < 0``) the shading normal is negated. In the local frame ``si.wi``
points to the viewer, ``wo`` to the light; negating N maps z -> -z for both, and leaves
R.V unchanged. Shininess 0 gives spec = 1 wherever N.L > 0 (0^0 = 1).

Sampling is cosine-weighted on the viewer's side, so path tracing (``kind: physical``,
``direct``) and area lights stay consistent. The classes need a Mitsuba variant: call
:func:`register` after :func:`renderlab.reference.variant.import_mitsuba`.
"""

from __future__ import annotations

import math

__all__ = ["PLUGIN", "register", "textbook_bsdf_dict"]

#: The plugin name for ``mi.load_dict``.
PLUGIN = "renderlab_textbook"

_CLASSES: dict = {}


def _color(props, key, default):
    if key in props.keys():
        v = props[key]
        if isinstance(v, (int, float)):
            return (float(v),) * 3
        return tuple(float(c) for c in v)
    return default


def _make_class(mi, dr):
    inv_pi = 1.0 / math.pi

    class TextbookBSDF(mi.BSDF):
        """kd/pi cos + ks/pi (R.V or N.H)^n, two-sided; props ``kd``, ``ks``, ``shininess``,
        ``specular`` ("phong" | "blinn")."""

        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.kd = _color(props, "kd", (0.5, 0.5, 0.5))
            self.ks = _color(props, "ks", (0.0, 0.0, 0.0))
            self.shininess = float(props["shininess"]) if "shininess" in props.keys() else 32.0
            self.specular = str(props["specular"]) if "specular" in props.keys() else "phong"
            if self.specular not in ("phong", "blinn"):
                raise ValueError(f"specular must be phong or blinn, got {self.specular!r}")
            flags = (mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide
                     | mi.BSDFFlags.BackSide)
            self.m_flags = flags
            self.m_components = [flags]

        def _side(self, si):
            """-1 where the viewer sees the back of the geometric surface, else +1."""
            wi_world = si.sh_frame.to_world(si.wi)
            return dr.select(dr.dot(mi.Vector3f(si.n), wi_world) < 0, -1.0, 1.0)

        def _eval(self, si, wo):
            wi = si.wi
            s = self._side(si)  # two-sided flip, decided per face
            wo_z = wo.z * s
            lit = wo_z > 0
            if self.specular == "phong":
                x = dr.dot(mi.reflect(wo), wi)  # R.V is unchanged by flipping N
            else:
                h = dr.normalize(wi + wo)
                x = h.z * s
            has = lit & ((x > 0) | (self.shininess == 0))  # 0^0 = 1
            spec = dr.select(has, dr.power(dr.maximum(x, 1e-30), self.shininess), mi.Float(0.0))
            kd = mi.Color3f(*self.kd) * inv_pi
            ks = mi.Color3f(*self.ks) * inv_pi
            value = kd * dr.maximum(wo_z, 0.0) + ks * spec
            return dr.select(lit, value, mi.Color3f(0.0)), s

        def eval(self, ctx, si, wo, active=True):
            value, _ = self._eval(si, wo)
            return dr.select(active, value, mi.Color3f(0.0))

        def pdf(self, ctx, si, wo, active=True):
            s = self._side(si)
            z = wo.z * s
            return dr.select(active & (z > 0), z * inv_pi, mi.Float(0.0))

        def eval_pdf(self, ctx, si, wo, active=True):
            return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

        def sample(self, ctx, si, sample1, sample2, active=True):
            s = self._side(si)
            local = mi.warp.square_to_cosine_hemisphere(sample2)
            wo = mi.Vector3f(local.x, local.y, local.z * s)
            pdf = local.z * inv_pi
            bs = dr.zeros(mi.BSDFSample3f)
            bs.wo = wo
            bs.pdf = pdf
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.DiffuseReflection)
            bs.sampled_component = mi.UInt32(0)
            value, _ = self._eval(si, wo)
            ok = active & (pdf > 0)
            weight = dr.select(ok, value / dr.maximum(pdf, 1e-30), mi.Color3f(0.0))
            bs.pdf = dr.select(ok, pdf, mi.Float(0.0))
            return bs, weight

        def eval_diffuse_reflectance(self, si, active=True):
            return mi.Color3f(*self.kd)

        def to_string(self):
            return (f"TextbookBSDF[kd={self.kd}, ks={self.ks}, n={self.shininess}, "
                    f"{self.specular}]")

    return TextbookBSDF


def register():
    """Register the plugin for the current variant; return the class. Idempotent."""
    import drjit as dr
    import mitsuba as mi

    variant = mi.variant()
    if variant not in _CLASSES:
        cls = _make_class(mi, dr)
        mi.register_bsdf(PLUGIN, lambda props: cls(props))
        _CLASSES[variant] = cls
    return _CLASSES[variant]


def textbook_bsdf_dict(kd, ks, shininess: float, specular: str) -> dict:
    """The ``mi.load_dict`` entry for one material (after :func:`register`)."""
    return {"type": PLUGIN, "kd": [float(c) for c in kd], "ks": [float(c) for c in ks],
            "shininess": float(shininess), "specular": str(specular)}
