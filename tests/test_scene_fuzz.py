"""The scene fuzzer: valid and mutated scene files through ``validate`` and ``render``.

A hypothesis strategy builds scene files from the schema (choices, bounds and field names
are read from ``renderlab.config.schema`` and the method registries), valid ones and
mutated ones: keys dropped or misspelt, types swapped, numbers pushed to 0, to negative
values, to 1e-300 and 1e300, the YAML text cut short, mesh files truncated, filled with
garbage or given a Latin-1 byte. Each example runs ``renderlab validate F`` and
``renderlab render F --out DIR`` in-process, at 8x8 to 32x32 pixels, and the claim is:

* nothing escapes: no exception leaves the command (a traceback), exit codes are 0 or 1,
  and every error line is one line starting with the scene file's name;
* nothing hangs: each example is bounded in time (``EXAMPLE_SECONDS``);
* nothing is lost or left half-done: a failed render leaves no output folder, a scene that
  validates renders (or is refused by the pipeline's last check, never by anything else),
  and no rendered image holds a NaN or Inf pixel (covered depths are finite; background
  depth is +inf by convention).

The test runs a few hundred examples; ``make fuzz`` runs thousands
(``python -m tests.test_scene_fuzz --examples N``) and prints the examples it ran and the
classes of error it met.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import io
import math
import re
import shutil
import signal
import struct
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Annotated, Literal, Optional, Union, get_args, get_origin

import annotated_types
import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from renderlab.cli import main
from renderlab.config import schema
from renderlab.raster.samples import SUPPORTED_SAMPLES
from renderlab.registry import SHADING, VISIBILITY

#: Wall-clock budget of one example (validate + render), numba's compilation of kernels
#: excluded; past it the example is a hang. A render at these sizes takes ~0.1 s.
EXAMPLE_SECONDS = 20.0
#: Examples in the test run (``make fuzz`` runs more).
TEST_EXAMPLES = 200


# --------------------------------------------------------------------------- schema walk
def _constraints(annotation, info: Optional[FieldInfo]) -> tuple:
    """(base type, {ge, gt, le, lt}) of a field, through ``Annotated`` layers."""
    bounds: dict = {}
    metadata = list(info.metadata) if info is not None else []
    while get_origin(annotation) is Annotated:
        args = get_args(annotation)
        annotation = args[0]
        for extra in args[1:]:
            metadata += list(extra.metadata) if isinstance(extra, FieldInfo) else [extra]
    for m in metadata:
        for name in ("ge", "gt", "le", "lt"):
            if isinstance(m, getattr(annotated_types, name.capitalize())):
                bounds[name] = getattr(m, name)
    return annotation, bounds


def _number(base, bounds: dict, soft: float = 10.0):
    """A number within the schema's bounds, kept modest (the renderer's sizes stay small)."""
    lo = bounds.get("ge", bounds.get("gt", -soft))
    hi = bounds.get("le", bounds.get("lt", soft))
    lo, hi = max(lo, -soft), min(hi, max(lo, 0) + soft)
    if base is int:
        lo_i, hi_i = math.ceil(lo + ("gt" in bounds)), math.floor(hi - ("lt" in bounds))
        return st.integers(lo_i, min(hi_i, lo_i + 4))
    return st.floats(lo, hi, exclude_min="gt" in bounds, exclude_max="lt" in bounds,
                     allow_nan=False).map(lambda x: round(x, 3)).filter(
        lambda x: ("gt" not in bounds or x > bounds["gt"]) and
                  ("lt" not in bounds or x < bounds["lt"]))


def from_annotation(annotation, info: Optional[FieldInfo] = None):
    """A strategy for raw (YAML-level) data of a schema annotation."""
    base, bounds = _constraints(annotation, info)
    origin, args = get_origin(base), get_args(base)
    if origin is Literal:
        return st.sampled_from(args)
    if origin in (Union, getattr(__import__("types"), "UnionType")):
        members = [a for a in args if a is not type(None)]
        parts = [from_annotation(m) for m in members]
        return st.one_of(*parts) if len(args) == len(members) else st.one_of(st.none(), *parts)
    if origin is tuple:
        return st.tuples(*[from_annotation(a) for a in args]).map(list)
    if origin is list:
        return st.lists(from_annotation(args[0]), min_size=1, max_size=3)
    if base is bool:
        return st.booleans()
    if base in (int, float):
        return _number(base, bounds)
    if isinstance(base, type) and issubclass(base, BaseModel):
        return model_data(base)
    return st.just(None)


def model_data(model, **fixed) -> st.SearchStrategy:
    """A mapping for `model`: every required field, some optional ones, `fixed` as given."""
    required, optional = {}, {}
    for name, info in model.model_fields.items():
        if info.exclude:
            continue
        strat = fixed.pop(name) if name in fixed else from_annotation(info.annotation, info)
        (required if info.is_required() else optional)[name] = strat
    for name, strat in fixed.items():
        required[name] = strat
    return st.fixed_dictionaries(required, optional=optional)


# --------------------------------------------------------------------------- valid scenes
coord = st.floats(-4, 4, allow_nan=False).map(lambda x: round(x, 2))
vec3 = st.lists(coord, min_size=3, max_size=3)
unit = st.floats(0, 1).map(lambda x: round(x, 3))
color = st.one_of(unit, st.lists(unit, min_size=3, max_size=3))
SHAPE_MODELS = {get_args(m.model_fields["type"].annotation)[0]: m
                for m in get_args(get_args(schema.Shape)[0])}
MESH_KINDS = ["obj", "stl_ascii", "stl_binary", "ply"]
SMALL = {"subdivisions": st.integers(0, 2), "stacks": st.integers(2, 8),
         "slices": st.integers(3, 10), "segments": st.integers(3, 12), "rings": st.integers(3, 8)}


def shape_data(kind: str):
    model = SHAPE_MODELS[kind]
    fixed = {k: v for k, v in SMALL.items() if k in model.model_fields}
    if kind == "polygons":
        fixed["vertices"] = st.just([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]])
        fixed["faces"] = st.just([[0, 1, 2, 3], [0, 1, 4], [1, 2, 4]])
    if kind == "mesh":
        fixed["path"] = st.sampled_from(MESH_KINDS).map(lambda k: f"mesh_{k}." + k.split("_")[0])
    return model_data(model, type=st.just(kind), **fixed)


@st.composite
def camera_data(draw):
    kind = draw(st.sampled_from(["perspective", "orthographic"]))
    d = draw(st.floats(3, 9))
    theta, phi = draw(st.floats(0, 2 * math.pi)), draw(st.floats(-1.2, 1.2))
    origin = [round(d * math.cos(phi) * math.sin(theta), 3), round(d * math.sin(phi), 3),
              round(d * math.cos(phi) * math.cos(theta), 3)]
    model = schema.PerspectiveCamera if kind == "perspective" else schema.OrthographicCamera
    extra = {"height": st.floats(1, 8).map(lambda x: round(x, 2))} if kind != "perspective" else {}
    return draw(model_data(model, type=st.just(kind), origin=st.just(origin),
                           target=st.lists(st.floats(-0.5, 0.5).map(lambda x: round(x, 2)),
                                           min_size=3, max_size=3),
                           up=st.just([0, 1, 0]), near=st.sampled_from([0.01, 0.1, 0.5]),
                           far=st.sampled_from([50, 100, 1000]), **extra))


def light_data():
    return st.one_of(
        model_data(schema.AmbientLight, type=st.just("ambient"), intensity=color),
        model_data(schema.PointLight, type=st.just("point"), position=vec3,
                   intensity=st.floats(0, 30).map(lambda x: round(x, 2)),
                   attenuation=st.just([1, 0, 0.5])),
        model_data(schema.DirectionalLight, type=st.just("directional"),
                   direction=st.just([-1, -1, -0.5]), intensity=color),
        model_data(schema.AreaLight, type=st.just("area"), center=st.just([0, 4, 0]),
                   u=st.just([1, 0, 0]), v=st.just([0, 0, 1]), radiance=color,
                   samples=st.sampled_from([1, 4])),
    )


@st.composite
def scene_data(draw):
    names = draw(st.lists(st.sampled_from(["red", "floor", "glass", "wax"]), min_size=1,
                          max_size=3, unique=True))
    materials = {n: draw(model_data(schema.Material, ka=color, kd=color, ks=color,
                                    shininess=st.floats(0, 100).map(round),
                                    opacity=st.sampled_from([1, 1, 0.5])))
                 for n in names}
    objects = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(sorted(SHAPE_MODELS)))
        transform = draw(st.fixed_dictionaries({}, optional={
            "scale": st.one_of(st.floats(0.3, 2).map(lambda x: round(x, 2)),
                               st.lists(st.floats(0.3, 2).map(lambda x: round(x, 2)),
                                        min_size=3, max_size=3)),
            "rotate": st.fixed_dictionaries({"axis": st.just([0, 1, 0]),
                                             "angle": st.floats(-180, 180).map(round)}),
            "translate": vec3}))
        objects.append(draw(model_data(
            schema.SceneObject, shape=shape_data(kind), material=st.sampled_from(names),
            name=st.none(), transform=st.just(transform),
            shading=st.one_of(st.none(), st.sampled_from(SHADING.names())))))
    for i, obj in enumerate(objects):
        obj["name"] = f"o{i}"
    render = draw(st.fixed_dictionaries({}, optional={
        "visibility": st.sampled_from(VISIBILITY.names()),
        "shading": st.sampled_from(SHADING.names()),
        "samples": st.sampled_from([s for s in SUPPORTED_SAMPLES if s <= 4]),
        "backface_culling": from_annotation(schema.RenderSettings.model_fields[
            "backface_culling"].annotation),
        "specular": from_annotation(schema.RenderSettings.model_fields["specular"].annotation),
        "depth_cue": st.just({"near": 2, "far": 12, "min": 0.25, "max": 1.0})}))
    return {
        "image": {"width": draw(st.integers(8, 32)), "height": draw(st.integers(8, 32)),
                  "background": draw(color)},
        "camera": draw(camera_data()),
        "materials": materials,
        "objects": objects,
        "lights": draw(st.lists(light_data(), max_size=3)),
        "render": render,
        "output": {"formats": ["png", "exr"]},
    }


# --------------------------------------------------------------------------- mesh files
def mesh_bytes(kind: str) -> bytes:
    """A closed tetrahedron in each format."""
    v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    f = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    if kind == "obj":
        return ("# tetrahedron\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in v)
                + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)).encode()
    if kind == "ply":
        return ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                "property float z\nelement face 4\nproperty list uchar int vertex_indices\n"
                "end_header\n" + "".join(f"{x} {y} {z}\n" for x, y, z in v)
                + "".join(f"3 {a} {b} {c}\n" for a, b, c in f)).encode()
    if kind == "stl_ascii":
        body = "".join("facet normal 0 0 0\nouter loop\n" + "".join(
            f"vertex {v[i][0]} {v[i][1]} {v[i][2]}\n" for i in tri) + "endloop\nendfacet\n"
            for tri in f)
        return f"solid t\n{body}endsolid t\n".encode()
    out = b"binary tetrahedron".ljust(80, b" ") + struct.pack("<I", len(f))
    for tri in f:
        out += struct.pack("<12fH", 0, 0, 0, *[c for i in tri for c in v[i]], 0)
    return out


MESH_MUTATIONS = st.one_of(
    st.tuples(st.just("truncate"), st.floats(0, 0.95)),
    st.tuples(st.just("garbage"), st.integers(0, 2**32 - 1)),
    st.tuples(st.just("latin1"), st.floats(0, 1)),
)


def mutate_mesh(data: bytes, op) -> bytes:
    kind, arg = op
    if kind == "truncate":
        return data[:int(len(data) * arg)]
    if kind == "garbage":
        return bytes(np.random.default_rng(arg).integers(0, 256, 500, dtype=np.uint8))
    cut = data.find(b"\n", int(len(data) * arg))
    cut = len(data) if cut < 0 else cut
    return data[:cut] + b" # caf\xe9" + data[cut:]


# --------------------------------------------------------------------------- mutations
def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, path + (i,))


def _misspell(key: str, n: int) -> str:
    if len(key) > 2 and n % 3 == 0:
        return key[1] + key[0] + key[2:]
    if len(key) > 1 and n % 3 == 1:
        return key[:-1]
    return key + "x"


NUMBERS = [0, -1, -0.5, 1e-300, -1e-300, 1e300, -1e300, 1e16, float("nan"), 2**70]
SWAPS = ["text", 1, 2.5, [1, 2], {"a": 1}, None, True, [], "x" * 5000, "a\0b", "../" * 40]
OPS = st.one_of(
    st.tuples(st.just("drop"), st.integers(0, 10**6)),
    st.tuples(st.just("misspell"), st.integers(0, 10**6)),
    st.tuples(st.just("swap"), st.integers(0, len(SWAPS) - 1)),
    st.tuples(st.just("number"), st.integers(0, len(NUMBERS) - 1)),
    st.tuples(st.just("negate"), st.integers(0, 10**6)),
)


def mutate(data: dict, where: int, op) -> str:
    """Apply one mutation at the `where`-th path (modulo); return what it did."""
    paths = [p for p in _paths(data) if p]
    path = paths[where % len(paths)]
    parent = data
    for seg in path[:-1]:
        parent = parent[seg]
    key, kind = path[-1], op[0]
    value = parent[key]
    text = "/".join(map(str, path))
    if kind == "drop":
        if isinstance(parent, list):
            parent.pop(key)
        else:
            del parent[key]
        return f"drop {text}"
    if kind == "misspell" and isinstance(parent, dict):
        parent[_misspell(str(key), op[1])] = parent.pop(key)
        return f"misspell {text}"
    if kind == "swap":
        parent[key] = SWAPS[op[1]]
        return f"swap {text}={SWAPS[op[1]]!r}"
    if kind in ("number", "negate"):
        targets = [p for p in _paths(value) if isinstance(_get(value, p), (int, float))
                   and not isinstance(_get(value, p), bool)]
        if not targets:
            return f"(no number under {text})"
        sub = targets[(op[1] if kind == "negate" else where) % len(targets)]
        new = NUMBERS[op[1]] if kind == "number" else -abs(_get(value, sub)) - 1
        if sub:
            _set(value, sub, new)
        else:
            parent[key] = new
        return f"{kind} {text}{'/' + '/'.join(map(str, sub)) if sub else ''}={new!r}"
    return f"(no-op {kind} at {text})"


def _get(node, path):
    for seg in path:
        node = node[seg]
    return node


def _set(node, path, value):
    _get(node, path[:-1])[path[-1]] = value


@st.composite
def fuzz_case(draw):
    """(scene data, mesh files {name: bytes}, YAML text cut, description)."""
    data = draw(scene_data())
    meshes = {f"mesh_{k}." + k.split("_")[0]: mesh_bytes(k) for k in MESH_KINDS}
    did = []
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 2, 3]))):
        did.append(mutate(data, draw(st.integers(0, 10**6)), draw(OPS)))
    if draw(st.integers(0, 9)) == 0:
        name = draw(st.sampled_from(sorted(meshes)))
        op = draw(MESH_MUTATIONS)
        meshes[name] = mutate_mesh(meshes[name], op)
        did.append(f"mesh {name} {op[0]}")
    cut = draw(st.one_of(st.none(), st.none(), st.none(), st.floats(0, 1)))
    if cut is not None:
        did.append(f"cut the YAML at {cut:.0%}")
    tail = draw(st.one_of(*[st.just("")] * 30, st.integers(2, 9).map(_laughs),
                          st.integers(10, 3000).map(_nested)))
    if tail:
        did.append(f"append {tail.splitlines()[0][:40]}...")
    return data, meshes, (cut, tail), did


def _laughs(levels: int) -> str:
    """A "billion laughs" block: `levels` anchors of nine aliases of the previous one."""
    items = ["&a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"] + [
        f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels + 1)]
    return "# laughs\nsweep:\n  render.samples:\n" + "".join(f"    - {it}\n" for it in items)


def _nested(depth: int) -> str:
    return f"# nested {depth}\nsweep:\n  render.samples: " + "[" * depth + "]" * depth + "\n"


# --------------------------------------------------------------------------- running
class Hang(Exception):
    pass


def _compiling(frame) -> bool:
    """True when the interrupted code is numba compiling a kernel (a first run, or one
    after a kernel's source changed): compile time is not the example's."""
    while frame is not None:
        name = frame.f_code.co_filename
        if "/numba/core/" in name or "/llvmlite/" in name:
            return True
        frame = frame.f_back
    return False


@contextlib.contextmanager
def time_limit(seconds: float):
    def on_alarm(signum, frame):
        if _compiling(frame):
            signal.setitimer(signal.ITIMER_REAL, seconds)      # JIT: give it more time
            return
        raise Hang(f"example took more than {seconds} s (JIT compilation excluded)")
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


_PREFIX = re.compile(r"^(?:renderlab: error: )?(?:\S+?\.yaml(?::\d+:\d+)?: )?(?:override '.*?': )?"
                     r"(?:[A-Za-z_][\w\[\]'.\-]*: )?")


def error_class(line: str) -> str:
    """An error line without its place and values: what kind of problem it is."""
    msg = re.sub(r"sweep point \S+: ", "", _PREFIX.sub("", line))
    msg = re.sub(r"'[^']*' -> \S+: ", "", msg)                  # a mesh file's path
    msg = re.sub(r"/\S+", "<path>", msg).split(";")[0]
    msg = re.sub(r"'[^']*'", "'_'", msg)
    msg = re.sub(r"-?\d[\d.e+\-]*", "#", msg)
    msg = re.sub(r"\[[^\]]*\]", "[_]", msg)
    return " ".join(msg.split()[:7])


class Stats:
    def __init__(self):
        self.examples = 0
        self.outcomes = collections.Counter()
        self.classes = collections.Counter()
        self.first = {}
        self.slowest = (0.0, "")
        self.slowest_text = ""
        self.log: list[str] = []


def run_case(case, stats: Stats, verbose: bool = False) -> None:
    """Run one example; raise AssertionError when the claim fails."""
    data, meshes, (cut, tail), did = case
    tmp = Path(tempfile.mkdtemp(prefix="renderlab-fuzz-"))
    try:
        for name, content in meshes.items():
            (tmp / name).write_bytes(content)
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
        if cut is not None:
            text = text[:int(len(text) * cut)]
        elif tail:
            text += tail
        path = tmp / "scene.yaml"
        path.write_text(text)
        out = tmp / "out"
        t0 = time.perf_counter()
        with time_limit(EXAMPLE_SECONDS), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            v_code, v_err = _call(["validate", str(path)])
            r_code, r_err = _call(["render", str(path), "--out", str(out)])
        took = time.perf_counter() - t0
        what = "; ".join(did) or "valid"
        if took > stats.slowest[0]:
            stats.slowest = (took, what)
            stats.slowest_text = text
        for w in caught:
            if issubclass(w.category, (RuntimeWarning, UserWarning)):
                raise AssertionError(f"a warning escaped ({what}): {w.category.__name__}: "
                                     f"{w.message}")
        assert v_code in (0, 1) and r_code in (0, 1), (v_code, r_code, what)
        for line in v_err + r_err:
            assert "Traceback" not in line, (line, what)
        for line in v_err:
            assert line.startswith(str(path)), (line, what)
        for line in r_err:
            assert line.startswith(f"renderlab: error: {path}") or \
                   line.startswith("renderlab: warning: "), (line, what)
        errors = [line for line in r_err if line.startswith("renderlab: error:")]
        if v_code == 0:
            assert not v_err, (v_err, what)
            if r_code != 0:
                assert all("came out non-finite" in line for line in errors), (errors, what)
        else:
            assert v_err and r_code == 1, (v_err, r_err, what)
        if r_code == 0:
            _check_images(out, what)
            outcome = "rendered"
        else:
            assert not out.exists(), f"a failed render left {out} behind ({what})"
            assert errors, (r_err, what)
            outcome = "refused"
        stats.examples += 1
        stats.outcomes[outcome] += 1
        for line in v_err or errors:
            cls = error_class(line)
            stats.classes[cls] += 1
            stats.first.setdefault(cls, line)
        stats.log.append(f"{stats.examples:5d} {outcome:8s} {took * 1e3:7.1f} ms  {what}")
        if verbose:
            print(stats.log[-1], flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _call(argv) -> tuple[int, list[str]]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue().splitlines()


def _check_images(out: Path, what: str) -> None:
    """The written files: run.json and at least one image; the EXR (when output.formats
    asks for one) holds finite RGB, and depth that is finite or +inf (background)."""
    from renderlab.io.images import read_exr

    written = {p.name for p in out.iterdir()}
    assert "run.json" in written and written & {"image.png", "image.exr", "image.tif"}, \
        (written, what)
    if "image.exr" in written:
        exr = read_exr(out / "image.exr")
        assert np.isfinite(exr["RGB"]).all(), f"non-finite pixels in {out} ({what})"
        if "Z" in exr:
            z = exr["Z"]
            assert not np.isnan(z).any() and not (z == -np.inf).any(), (what,)


def summary(stats: Stats, seconds: float) -> str:
    lines = [f"fuzz: {stats.examples} examples in {seconds:.1f} s "
             f"({', '.join(f'{n} {k}' for k, n in stats.outcomes.most_common())}); slowest "
             f"{stats.slowest[0]:.2f} s ({stats.slowest[1]}); {len(stats.classes)} classes "
             f"of error:"]
    for cls, n in stats.classes.most_common():
        lines.append(f"  {n:6d}  {cls}")
    return "\n".join(lines)


def fuzz(examples: int, verbose: bool = False, seed: Optional[int] = None) -> Stats:
    stats = Stats()

    @settings(max_examples=examples, deadline=None, database=None, derandomize=seed is None,
              suppress_health_check=list(HealthCheck), print_blob=True)
    @given(case=fuzz_case())
    def one(case):
        run_case(case, stats, verbose)

    if seed is not None:
        one = __import__("hypothesis").seed(seed)(one)
    one()
    return stats


# --------------------------------------------------------------------------- the test
def test_fuzzed_scenes_never_crash_hang_or_write_nan(capsys):
    t0 = time.perf_counter()
    stats = fuzz(TEST_EXAMPLES)
    with capsys.disabled():
        print("\n" + summary(stats, time.perf_counter() - t0))
    assert stats.examples >= TEST_EXAMPLES // 2
    assert stats.outcomes["rendered"] and stats.outcomes["refused"]


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="Fuzz renderlab validate / render with scene files "
                                             "built from the schema, valid and mutated.")
    ap.add_argument("--examples", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=None, help="random seed (default: fixed)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every example")
    a = ap.parse_args()
    start = time.perf_counter()
    result = fuzz(a.examples, a.verbose, a.seed)
    if not a.verbose:
        print("\n".join(result.log[:20] + (["  ..."] if len(result.log) > 20 else [])))
    print(summary(result, time.perf_counter() - start))
    for cls, line in result.first.items():
        print(f"  e.g. {line[:200]}")
    print(f"the slowest example ({result.slowest[0]:.2f} s):\n{result.slowest_text}")
    sys.exit(0)
