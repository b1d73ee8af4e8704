"""The painter's animation: one frame per step (per batch of surfaces when there are many),
split pieces and reorders recorded, and its last frame is the depth-sort render itself."""

import math

import numpy as np
import pytest
from PIL import Image

import renderlab
from renderlab.config.loader import scene_from_dict
from renderlab.explain import explain
from renderlab.visibility.depth_sort.explain import MAX_FRAMES
from renderlab.io.images import srgb8
from tests.helpers import ROOT


def crossing(width=40, height=30, samples=1, implementation="kernel"):
    """Two planes crossing each other (interpenetration): the depth sort must split."""
    objs = [{"name": f"p{k}", "shape": {"type": "plane", "size": [2, 2]}, "material": f"m{k}",
             "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90 + a}}}
            for k, a in enumerate((35, -35))]
    return scene_from_dict({
        "name": "crossing",
        "image": {"width": width, "height": height, "background": [0.1, 0.1, 0.15]},
        "camera": {"type": "perspective", "origin": [0.4, 0.5, 4], "target": [0, 0, 0],
                   "fov": 45},
        "materials": {"m0": {"kd": [0.8, 0.2, 0.1]}, "m1": {"kd": [0.1, 0.3, 0.9]}},
        "objects": objs,
        "lights": [{"type": "ambient", "intensity": 0.3},
                   {"type": "directional", "direction": [-0.3, -0.5, -1], "intensity": 0.8}],
        "render": {"visibility": "depth_sort", "shading": "phong", "backface_culling": "off",
                   "samples": samples, "depth_sort": {"implementation": implementation}}})


def _frames(path):
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB")))
    return out


def _check(scene, tmp_path):
    doc = explain(scene, tmp_path, reference=False)
    ds = doc["depth_sort"]
    frames = _frames(tmp_path / doc["figures"]["depth_sort_animation"])
    plain = renderlab.render(scene)                     # a render with recording off
    k = plain.stats["visibility"]["pieces"]
    assert ds["pieces_painted"] == k
    assert ds["pieces_per_frame"] == max(1, math.ceil(k / MAX_FRAMES))
    assert len(frames) == ds["frames"] == math.ceil(k / ds["pieces_per_frame"])
    x, y, w, h = ds["frame_layout"]["render_box"]
    f = ds["frame_layout"]["scale"]
    last = frames[-1][y:y + h, x:x + w]
    want = srgb8(plain.image)                           # image.png's pixels
    assert np.array_equal(last[::f, ::f], want)
    assert np.array_equal(last, np.repeat(np.repeat(want, f, 0), f, 1))
    assert ds["replay_matches_render"]
    return doc, frames


def test_crossing_planes_one_frame_per_piece_with_splits(tmp_path):
    scene = crossing()
    doc, frames = _check(scene, tmp_path)
    ds = doc["depth_sort"]
    st = renderlab.render(scene).stats["visibility"]
    assert ds["pieces_per_frame"] == 1 and len(frames) == st["pieces"]
    assert st["splits"] > 0 and ds["splits"] == st["splits"]
    assert ds["reorders"] == st["reorders"] > 0
    assert ds["pieces_split"] > 0
    assert all(e["test"] == ("none" if e["kind"] == "reorder" else "cycle")
               for e in ds["events"])
    # the painting grows: the first frame shows less than the last
    x, y, w, h = ds["frame_layout"]["render_box"]
    first, last = frames[0][y:y + h, x:x + w], frames[-1][y:y + h, x:x + w]
    bg = first[0, 0]
    assert (first != bg).any(axis=2).sum() < (last != bg).any(axis=2).sum()


def test_the_reference_animates_the_kernels_painting(tmp_path):
    """``implementation: reference`` records its own walk: the same frames, events and
    counts as the kernel's."""
    kernel, frames_k = _check(crossing(), tmp_path / "kernel")
    ref, frames_r = _check(crossing(implementation="reference"), tmp_path / "reference")
    for key in ("pieces_painted", "frames", "reorders", "splits", "pieces_split"):
        assert ref["depth_sort"][key] == kernel["depth_sort"][key], key
    assert all(np.array_equal(a, b) for a, b in zip(frames_k, frames_r))


@pytest.mark.parametrize("name,extra", [
    ("concave-torus", ["image.width=48", "image.height=36"]),
    ("coloured-lights", ["image.width=48", "image.height=36", "render.samples=4"])])
def test_configs_batch_frames_and_end_on_the_render(name, extra, tmp_path):
    scene = renderlab.load_scene(ROOT / f"configs/{name}.yaml",
                                 extra + ["render.visibility=depth_sort"])
    doc, _ = _check(scene, tmp_path)
    assert doc["depth_sort"]["pieces_per_frame"] > 1      # hundreds of pieces: batched


def floor_and_card(width=40, height=30):
    """A floor much larger than the view (its pieces' outlines run far off screen) and a
    card standing on it."""
    objs = [{"name": "floor", "shape": {"type": "plane", "size": [30, 30]}, "material": "m0",
             "transform": {"translate": [0, -0.5, 0]}},
            {"name": "card", "shape": {"type": "plane", "size": [1, 1]}, "material": "m1",
             "transform": {"rotate": {"axis": [1, 0, 0], "angle": 90}}}]
    return scene_from_dict({
        "name": "floor-and-card",
        "image": {"width": width, "height": height, "background": [0.1, 0.1, 0.15]},
        "camera": {"type": "perspective", "origin": [0.3, 0.6, 3], "target": [0, 0, 0],
                   "fov": 50},
        "materials": {"m0": {"kd": [0.8, 0.2, 0.1]}, "m1": {"kd": [0.1, 0.3, 0.9]}},
        "objects": objs,
        "lights": [{"type": "ambient", "intensity": 0.3},
                   {"type": "directional", "direction": [-0.3, -0.5, -1], "intensity": 0.8}],
        "render": {"visibility": "depth_sort", "shading": "phong", "backface_culling": "off"}})


def test_outlines_stay_in_their_panel_and_panels_have_titles(tmp_path):
    """Every outline pixel lies inside the annotated panel: none in the title strip, the
    gap, the painting panel or the caption, though the floor's pieces reach far outside
    the view; both panels are titled."""
    from renderlab.visibility.depth_sort.explain import JUST_PAINTED, SPLIT_PIECE

    doc, frames = _check(floor_and_card(), tmp_path)
    layout = doc["depth_sort"]["frame_layout"]
    assert len(layout["titles"]) == 2 and all(layout["titles"])
    ax, ay, aw, ah = layout["annotated_box"]
    rx, ry, rw, rh = layout["render_box"]
    assert ay > 0 and ry > 0                      # room above the panels for the titles
    outline_seen = False
    for k, frame in enumerate(frames):
        outline = np.zeros(frame.shape[:2], bool)
        for colour in (JUST_PAINTED, SPLIT_PIECE):
            outline |= (frame == colour).all(axis=2)
        inside = np.zeros_like(outline)
        inside[ay:ay + ah, ax:ax + aw] = True
        # the painting panel shows the image only: compare it with the annotated one's
        # pixels that are not outline
        left = frame[ry:ry + rh, rx:rx + rw]
        right = frame[ay:ay + ah, ax:ax + aw]
        plain = ~outline[ay:ay + ah, ax:ax + aw]
        assert np.array_equal(left[plain], right[plain]), f"frame {k}: painting panel marked"
        assert not (outline & ~inside).any(), (
            f"frame {k}: {int((outline & ~inside).sum())} outline pixels outside their panel")
        outline_seen |= outline.any()
    assert outline_seen
    # the titles are drawn: dark pixels in the strip above each panel
    strip = frames[0][:ay]
    for x0, x1 in ((rx, rx + rw), (ax, ax + aw)):
        assert (strip[:, x0:x1].max(axis=2) < 80).any()
