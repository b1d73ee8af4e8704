"""One registry per stage: the methods renderlab knows, and what each one needs.

Every visibility and shading method is one module or package that declares a :class:`Method`
next to its code, and one line in its stage's package (``renderlab/visibility/__init__.py``,
``renderlab/shading/__init__.py``) that registers it. Everything else reads the registry:

* the schema's choices (``render.visibility``, ``render.shading``, ``objects[i].shading``)
  and the options block ``render.<method>`` of a method with an options model;
* the plan (which method runs, what it needs, what is skipped and why);
* the pipeline's dispatch, which passes a method its options and inputs generically;
* ``renderlab --help`` and the enumeration of a stage's methods for sweeps.

A stage's registry is filled the first time it is read (importing its package), so the
schema can ask for the names without importing any numba kernel at module import.

Examples
--------
>>> from renderlab.registry import VISIBILITY
>>> "zbuffer" in VISIBILITY.names()
True
>>> VISIBILITY["abuffer"].produces
frozenset({'fragment_lists'})
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

from pydantic import BaseModel, ConfigDict

__all__ = ["Method", "MethodOptions", "Registry", "VISIBILITY", "SHADING", "INPUTS",
           "implementation_note"]

#: What a method may declare in ``needs`` and ``produces``, and what each means.
INPUTS = {
    "face_opacity": "(nf,) float64 per-face opacity, or None when every face is opaque "
                    "(keyword ``opacity``)",
    "vertex_normals": "smooth per-vertex normals (Geometry.normals)",
    "subsamples": "several samples per pixel carry information (render.samples > 1)",
    "fragment_lists": "per-pixel fragment lists (FragmentBuffer.lists), composited by the "
                      "shading stage",
    "culling": "back-face detection on every object whatever render.backface_culling says "
               "(culling is the method)",
    "sample_pattern": "render.sample_pattern (keyword ``pattern``): where the sub-pixel "
                      "samples lie, :func:`renderlab.raster.samples.sample_offsets`; a method "
                      "without it samples the grid only",
    "coverage": "render.coverage (keyword ``coverage``): ``exact``, each fragment's coverage "
                "is its triangle's area clipped to the pixel, not a count of samples",
    "record": "what the method did, for renderlab explain: with render(record=True) the "
              "pipeline passes keyword ``record`` (a dict the method fills, returned as "
              "Result.record); plain renders pass nothing and the method does no extra work",
}


class MethodOptions(BaseModel):
    """Base of a method's options model: the block ``render.<method name>`` of a scene.

    Like every scene model it forbids unknown keys, rejects NaN and Inf and is frozen.
    Every field needs a default: a scene that does not mention the method's block gets them.
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True,
                              validate_default=True)


@dataclass(frozen=True)
class Method:
    """A registered method of one stage.

    Attributes
    ----------
    name : str
        The value a scene file uses (``render.visibility: zbuffer``).
    stage : {"visibility", "shading"}
    run : callable
        Visibility: ``run(geometry, camera, front_mask, samples, **options, **inputs) ->
        FragmentBuffer``. Shading: ``run(fragments, geometry, camera, materials, lights,
        specular, *, stats) -> (H, W, 3) float32``. Options are the fields of ``options``;
        inputs the keywords of the ``needs`` entries listed in :data:`INPUTS` that have one.
    summary : str
        One line for ``--help``: a short title, a colon, what the method does (in the
        course's words).
    options : type of MethodOptions, optional
        Its options model, read from ``render.<name>``; None for a method without options.
    needs : frozenset of str
        Inputs it reads (keys of :data:`INPUTS`).
    produces : frozenset of str
        Extras it leaves in the FragmentBuffer (``fragment_lists``), or ``record``: it fills
        the ``record`` dict it is given by ``render(record=True)`` (``renderlab explain``).
    equivalent : str, optional
        A method that gives the identical image when the scene needs nothing this one
        produces beyond a depth buffer (no transparency, one sample): the plan runs that
        one instead and says so.
    note : callable, optional
        ``note(options) -> str``: the plan's description of this run (default: the name).
    figures : tuple of str
        The figures ``renderlab explain`` draws for the method (explain.json's ``figures``
        keys), in writing order; drawn by ``explain``.
    explain : str, optional
        The dotted module that draws ``figures``: ``explain_part(ctx) -> (figures,
        numbers)`` (:mod:`renderlab.explain`), and optionally ``describe(numbers, name) ->
        str``, a few words on a figure for the command's printed line.
    scratch_bytes : int
        Bytes per sample the method holds beside its FragmentBuffer while it runs (the
        plan's memory estimate): 4 for the methods that decide an (H, W, S) int32 triangle
        id per sample, 0 for those that rasterize straight into the buffer.
    """

    name: str
    stage: str
    run: Callable
    summary: str
    options: type | None = None
    needs: frozenset = frozenset()
    produces: frozenset = frozenset()
    equivalent: str | None = None
    note: Callable | None = None
    figures: tuple = ()
    explain: str | None = None
    scratch_bytes: int = 4

    def __post_init__(self):
        unknown = (set(self.needs) | set(self.produces)) - set(INPUTS)
        if unknown:
            raise ValueError(f"method {self.name!r}: unknown needs/produces {sorted(unknown)}; "
                             f"known: {sorted(INPUTS)}")
        if self.options is not None and not issubclass(self.options, MethodOptions):
            raise TypeError(f"method {self.name!r}: options must subclass MethodOptions")
        if bool(self.figures) != bool(self.explain):
            raise ValueError(f"method {self.name!r}: figures and explain go together (the "
                             f"figures' names and the module that draws them)")

    @property
    def title(self) -> str:
        """The summary's part before its first colon ("depth buffer")."""
        return self.summary.split(":")[0]

    def __call__(self, *args, **kwargs):
        return self.run(*args, **kwargs)

    def describe(self, options=None) -> str:
        """The plan's line for this method with ``options`` (its options model instance)."""
        return self.note(options) if self.note is not None else self.name


def implementation_note(name: str, words) -> Callable:
    """A ``note`` for a method with an ``implementation`` option (:class:`Method`).

    Parameters
    ----------
    name : str
        The method's name.
    words : str or callable
        What the run does, or ``words(options) -> str`` when that depends on the options.

    Returns
    -------
    callable
        ``note(options) -> "<name> (<implementation>): <words>"``.
    """
    def note(options) -> str:
        text = words(options) if callable(words) else words
        return f"{name} ({options.implementation}): {text}"
    return note


@dataclass
class Registry(Mapping):
    """The methods of one stage, by name, in registration order.

    A read-only mapping of name -> :class:`Method` (a Method is callable, so
    ``VISIBILITY["zbuffer"](geometry, camera, None, 1)`` runs it).

    Parameters
    ----------
    stage : str
    package : str
        The package whose import registers the built-in methods.
    planned : dict of str to str
        Names the scene format defines whose methods have not landed: accepted by the
        schema, stopped by the plan with "not available yet" and the reason.
    """

    stage: str
    package: str
    planned: dict = field(default_factory=dict)
    _methods: dict = field(default_factory=dict, repr=False)
    _loaded: bool = field(default=False, repr=False)

    def _load(self) -> None:
        if not self._loaded:
            self._loaded = True
            importlib.import_module(self.package)

    def register(self, method: Method) -> Method:
        """Add ``method``; its name must be new to this stage. Returns it."""
        if method.stage != self.stage:
            raise ValueError(f"{method.name!r} is a {method.stage} method, not {self.stage}")
        if method.name in self._methods:
            raise ValueError(f"{self.stage} method {method.name!r} is already registered")
        self._methods[method.name] = method
        self.planned.pop(method.name, None)
        return method

    def unregister(self, name: str) -> None:
        """Remove a method (tests that register a toy method clean up with this)."""
        self._methods.pop(name, None)

    def __getitem__(self, name: str) -> Method:
        self._load()
        return self._methods[name]

    def __iter__(self) -> Iterator[str]:
        self._load()
        return iter(list(self._methods))

    def __len__(self) -> int:
        self._load()
        return len(self._methods)

    def names(self, *, planned: bool = False) -> tuple:
        """Registered method names in order; with ``planned``, the planned ones after them."""
        self._load()
        return tuple(self._methods) + (tuple(self.planned) if planned else ())

    def options_models(self) -> dict:
        """{name: options model} of the methods that have one."""
        return {n: m.options for n, m in self.items() if m.options is not None}

    def help_text(self) -> str:
        """``name: summary`` lines for ``--help``."""
        lines = [f"  {m.name:<18}{m.summary}" for m in self.values()]
        lines += [f"  {n:<18}(not available yet: {why})" for n, why in self.planned.items()]
        return "\n".join(lines)


VISIBILITY = Registry("visibility", "renderlab.visibility")
SHADING = Registry("shading", "renderlab.shading")
