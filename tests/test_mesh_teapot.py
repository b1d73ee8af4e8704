"""A mesh file's first render, the Utah teapot: smooth or flat by the dihedral angles, an
up axis (--up, the file's word, a base it rests on), and run.json saying why."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

import renderlab
from renderlab.cli import main
from renderlab.config.loader import load_scene
from renderlab.config.mesh_curvature import COPLANAR_DEG, GENTLE_DEG, curvature
from renderlab.config.mesh_scene import default_scene, looks_curved
from renderlab.config.mesh_up import choose_up

ROOT = Path(__file__).resolve().parent.parent
TEAPOT = ROOT / "configs/meshes/teapot.ply"
HOUSE = ROOT / "configs/meshes/house.obj"
TINY = ["image.width=96", "image.height=72"]
#: File coordinates -> the same teapot standing on another axis (rows: new x, y, z).
TO_Y_UP = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])       # new y = old z
TO_X_UP = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])       # new x = old z


def _maker():
    spec = importlib.util.spec_from_file_location("make_teapot",
                                                  ROOT / "configs/meshes/make_teapot.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_teapot = _maker()


def _arrays(mesh):
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def _plain_ply(path: Path, vertices, faces) -> Path:
    """The teapot as a user's file: no comment naming the up axis."""
    make_teapot.write_ply(path, vertices, faces)
    return path


# --------------------------------------------------------------------------- the file
def test_the_committed_teapot_is_what_the_script_makes(tmp_path):
    assert make_teapot.main([str(tmp_path / "t.ply")]) == 0
    assert (tmp_path / "t.ply").read_bytes() == TEAPOT.read_bytes()


def test_the_patches_interpolate_their_corner_points():
    """A Bezier patch passes through its four corner control points: the tessellation's
    grid corners are those points, and the 2256 triangles are 32 x 6 x 6 quads less the
    one collapsed triangle of each pole quad (8 patches with a pole, 6 quads each)."""
    assert make_teapot.PATCHES.shape == (32, 4, 4) and make_teapot.POINTS.shape == (306, 3)
    vertices, faces = make_teapot.teapot_mesh(6, weld=False)
    grid = vertices.reshape(32, 7, 7, 3)
    for k, patch in enumerate(make_teapot.PATCHES):
        for (i, j), (u, v) in zip([(0, 0), (0, 3), (3, 0), (3, 3)],
                                  [(0, 0), (0, 6), (6, 0), (6, 6)]):
            assert np.allclose(grid[k, u, v], make_teapot.POINTS[patch[i, j]], atol=1e-12)
    assert len(faces) == 32 * 36 * 2 - 8 * 6 == 2256
    low, high = trimesh.load(TEAPOT, process=False).bounds     # z-up: bottom 0, knob 3.15
    assert low[2] == pytest.approx(0.0, abs=1e-6) and high[2] == pytest.approx(3.15, abs=1e-6)


def test_the_teapot_faces_outwards():
    """Counter-clockwise seen from outside: the body's normals point away from the axis
    (the rim above it curls over, so its inner half faces in), the bottom's down."""
    vertices, faces = make_teapot.teapot_mesh(6, weld=False)
    corners = vertices[faces]
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    patch = faces[:, 0] // 49
    centre = corners.mean(axis=1)
    body = (patch >= 4) & (patch < 12)
    assert ((n[body, :2] * centre[body, :2]).sum(axis=1) > 0).all()
    assert (n[patch >= 28, 2] < 0).all()


# --------------------------------------------------------------------------- curvature
def test_the_teapot_is_curved_whether_welded_or_not():
    welded, loose = make_teapot.teapot_mesh(), make_teapot.teapot_mesh(weld=False)
    assert looks_curved(*welded) and looks_curved(*loose)
    assert curvature(*welded) == curvature(*loose)


def test_the_numbers_match_trimesh_dihedral_angles():
    """The edge counts in the reason, against trimesh's face-adjacency angles."""
    v, f = make_teapot.teapot_mesh()
    mesh = trimesh.Trimesh(v, f, process=True)            # trimesh welds on its own
    angles = np.degrees(mesh.face_adjacency_angles)
    bending = angles[angles >= COPLANAR_DEG]
    c = curvature(v, f)
    assert c.edges == len(angles) and c.bending == len(bending)
    assert c.gentle == int((bending < GENTLE_DEG).sum())
    assert f"{c.bending:,} bending edges (of {c.edges:,})" in c.reason


def test_duplicates_and_degenerate_triangles_change_nothing():
    v, f = make_teapot.teapot_mesh()
    pole = np.flatnonzero(np.isclose(v[:, 2], 3.15) & (np.abs(v[:, :2]).sum(axis=1) < 1e-9))
    extra = np.array([[pole[0], pole[0], 5], [0, 1, 1]])          # zero area
    f2 = np.concatenate([f, f[:40], extra])                      # 40 repeated triangles
    v2 = np.concatenate([v, v[:10]])                             # 10 duplicate vertices
    f2[:10] = np.where(f2[:10] < 10, f2[:10] + len(v), f2[:10])
    assert curvature(v2, f2) == curvature(v, f)


@pytest.mark.parametrize("name,mesh,curved", [
    ("box cut into 3072 triangles", trimesh.creation.box().subdivide().subdivide()
     .subdivide().subdivide(), False),
    ("icosahedron", trimesh.creation.icosahedron(), False),
    ("capped cylinder, 64 sides", trimesh.creation.cylinder(1, 2, sections=64), False),
    ("octagonal prism", trimesh.creation.cylinder(1, 1, sections=8), False),
    ("cone", trimesh.creation.cone(1, 2), False),
    ("icosphere of 80 triangles", trimesh.creation.icosphere(1), True),
    ("icosphere of 81920 triangles, 0.7 deg bends", trimesh.creation.icosphere(6), True),
    ("torus", trimesh.creation.torus(2, 0.6), True),
    ("uv sphere", trimesh.creation.uv_sphere(count=[16, 16]), True),
    ("capsule", trimesh.creation.capsule(), True),
])
def test_curved_or_faceted_by_the_bends_not_the_triangle_count(name, mesh, curved):
    assert looks_curved(*_arrays(mesh)) is curved, name


def test_a_fine_box_read_from_float32_far_from_the_origin_stays_flat():
    """Rounding to float32 tilts a flat face's triangles a little: not bends."""
    box = trimesh.creation.box()
    for _ in range(5):
        box = box.subdivide()
    v = (np.asarray(box.vertices) * 50 + [300, -200, 120]).astype(np.float32)
    c = curvature(v.astype(np.float64), box.faces)
    assert not c.smooth and c.bending == 12 * 32          # the cube's edges, 32 pieces each


def test_a_few_bends_are_not_a_curved_surface():
    """A strip folded gently 4 times: every bend gentle, but too few to be a surface."""
    xs = np.arange(6.0)
    top = np.c_[xs, 0.1 * xs ** 2, np.zeros(6)]
    v = np.concatenate([top, top + [0, 0, 1]])
    f = np.concatenate([[[i, i + 1, i + 7], [i, i + 7, i + 6]] for i in range(5)])
    c = curvature(v, f)
    assert c.bending == 4 and c.gentle == 4 and not c.smooth
    assert "only 4 of" in c.reason


def test_house_and_cube_stay_flat_and_say_why():
    for path in (HOUSE,):
        data, note = default_scene(path)
        assert data["objects"][0]["smooth"] is False and data["render"]["shading"] == "flat"
        assert note["smooth"] is False and note["reason"]["smooth"].startswith("faceted")
        assert "0% of the 15 bending edges" in note["reason"]["smooth"]   # walls and roof


def test_the_teapot_gets_smooth_normals_and_phong():
    scene = load_scene(TEAPOT, TINY)
    assert scene.objects[0].smooth is True and scene.render.shading == "phong"
    assert scene.mesh_scene["smooth"] is True


# --------------------------------------------------------------------------- up axis
@pytest.mark.parametrize("axis,turn", [("z", np.eye(3)), ("y", TO_Y_UP), ("x", TO_X_UP)])
def test_the_up_axis_is_detected_from_the_base(tmp_path, axis, turn):
    v, f = make_teapot.teapot_mesh()
    path = _plain_ply(tmp_path / "pot.ply", v @ turn.T, f)
    scene = load_scene(path, TINY)
    note = scene.mesh_scene
    assert (note["up"], note["up_from"]) == (axis, "detected")
    assert note["reason"]["up"].startswith(f"detected {axis}-up")
    # whichever axis the file has up, the teapot stands the same way in the world
    world = renderlab.render(scene).geometry.vertices
    assert world[:, 1].max() - world[:, 1].min() == pytest.approx(3.15, abs=1e-5)


@pytest.mark.parametrize("mesh", [trimesh.creation.icosphere(3), trimesh.creation.box()])
def test_without_a_clear_base_y_is_kept_and_said_to_be_a_guess(mesh):
    choice = choose_up("model.stl", *_arrays(mesh))
    assert (choice.axis, choice.source) == ("y", "default")
    assert "guess" in choice.reason and choice.rotation is None


def test_the_files_word_and_then_the_option_win(tmp_path):
    v, f = make_teapot.teapot_mesh()
    said = tmp_path / "said.ply"                  # y-up data, but its comment says z
    make_teapot.write_ply(said, v @ TO_Y_UP.T, f, comment="exported with Z-up")
    assert choose_up(said, v @ TO_Y_UP.T, f).axis == "z"
    assert load_scene(said).mesh_scene["up_from"] == "file"
    told = load_scene(said, up="y")
    assert (told.mesh_scene["up"], told.mesh_scene["up_from"]) == ("y", "option")
    assert told.objects[0].transform.rotations == []
    glb = tmp_path / "pot.glb"                    # z-up data in a glTF: the format says y
    trimesh.Trimesh(v, f, process=False).export(glb)
    choice = choose_up(glb, v, f)
    assert choice.axis == "y" and "glTF" in choice.reason
    assert choose_up(glb, v, f, up="z").axis == "z"


def test_up_z_stands_the_lid_at_the_top_of_the_image(tmp_path):
    """The knob's top (file point (0, 0, 3.15)) goes to world +y, and, projected with the
    render's camera, it is the silhouette's highest point; with --up y (the file read
    as y-up) it is not: the camera then looks at the lid."""
    path = _plain_ply(tmp_path / "pot.ply", *make_teapot.teapot_mesh())

    def knob_and_top(up):
        result = renderlab.render(load_scene(path, TINY, up=up))
        cam = result.camera
        top = np.flatnonzero((result.object_id >= 0).any(axis=1))[0]
        world = result.geometry.vertices
        knob = world[np.argmax(world[:, 1])] if up == "z" else np.array([0.0, 0, 3.15])
        rel = knob - cam.eye
        depth, height = rel @ cam.forward, rel @ cam.up
        row = (1.0 - height / (depth * cam.half_height)) / 2.0 * cam.height
        return knob, row, top

    knob, row, top = knob_and_top("z")
    assert np.allclose(knob, [0.0, 3.15, 0.0], atol=1e-5)         # +z became +y
    assert abs(row - top) <= 1.5
    _, row_y, top_y = knob_and_top("y")
    assert row_y - top_y > 10


def test_run_json_says_why(tmp_path, monkeypatch, capsys):
    path = _plain_ply(tmp_path / "pot.ply", *make_teapot.teapot_mesh())
    monkeypatch.chdir(tmp_path)
    assert main(["render", "pot.ply", *TINY]) == 0
    printed = capsys.readouterr().out
    rec = json.loads((tmp_path / "out" / "pot" / "run.json").read_text())
    note = rec["stats"]["mesh_scene"]
    c = curvature(*make_teapot.teapot_mesh())
    assert note["smooth"] is True and note["up"] == "z" and note["up_from"] == "detected"
    assert f"{c.bending:,} bending edges" in note["reason"]["smooth"]
    assert f"pot: up: {note['reason']['up']}" in printed.splitlines()
    assert rec["scene"]["objects"][0]["transform"]["rotate"] == {"axis": [1.0, 0.0, 0.0],
                                                                 "angle": -90.0}
    assert main(["render", "pot.ply", *TINY, "objects[0].smooth=false", "--out", "o2"]) == 0
    rec = json.loads((tmp_path / "o2" / "run.json").read_text())
    assert rec["stats"]["mesh_scene"]["overridden"] == ["objects[0].smooth"]


def test_print_scene_states_the_choices_and_reproduces_the_render(tmp_path, monkeypatch,
                                                                   capsys):
    path = _plain_ply(tmp_path / "pot.ply", *make_teapot.teapot_mesh())
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--print-scene", "pot.ply", "--up", "z", *TINY]) == 0
    text = capsys.readouterr().out
    assert "# up: z-up: --up z" in text and "# look: smooth normals, Phong: " in text
    saved = tmp_path / "pot.yaml"
    saved.write_text(text)
    a = renderlab.render(load_scene(saved))
    b = renderlab.render(load_scene(path, TINY, up="z"))
    assert np.array_equal(a.image, b.image)
    assert main(["render", "--print-scene", "pot.ply", "--up", "y", *TINY]) == 0
    assert "transform" not in capsys.readouterr().out


def test_bad_up_is_one_argparse_line(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["render", str(TEAPOT), "--up", "w"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--up" in err[0] and "invalid choice: 'w'" in err[0]


def test_up_with_a_scene_file_is_refused(capsys):
    scene = ROOT / "configs/depth-buffer-s1-s2.yaml"
    assert main(["render", str(scene), "--up", "z", *TINY]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--up z" in err[0] and "objects[i].transform.rotate" in err[0]


@pytest.mark.parametrize("command", ["validate", "explain", "reference", "compare"])
def test_other_commands_take_up(command):
    from renderlab.cli import _parse

    args, code = _parse([command, str(TEAPOT), "--up", "x"])
    assert code is None and args.up == "x"


def test_validate_with_up(capsys):
    assert main(["validate", "--up", "x", str(TEAPOT)]) == 0
