"""Shadow maps against closed forms: a sphere's shadow on a plane, lit surfaces without acne.

Scenes are built by the loader and the geometry builder; y is up (the plane shape lies in
y = 0, facing +y). The sphere is an icosphere, its silhouette between that of its
inscribed sphere (radius: the nearest face plane) and of the unit sphere it is inscribed
in, so the closed-form umbra is bracketed by the two radii; test points keep a few texels
from both.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderlab.errors import RenderlabError
from renderlab.scene.build import build_geometry
from renderlab.shadows import shadow_map
from renderlab.shadows.shadow_map import ShadowMaps
from tests.helpers import _triangle_hits, make_scene

R_SPHERE, H_CENTRE, H_LIGHT = 1.0, 2.0, 3.0   # radius, centre height, light above centre
PLANE = 24.0
UP = np.array([0.0, 1.0, 0.0])


def _scene(sphere: bool = True, subdivisions: int = 4):
    objects = [{"name": "floor", "shape": {"type": "plane", "size": [PLANE, PLANE]}}]
    if sphere:
        objects.append({"name": "ball",
                        "shape": {"type": "sphere", "subdivisions": subdivisions},
                        "transform": {"scale": R_SPHERE, "translate": [0, H_CENTRE, 0]}})
    return build_geometry(make_scene(objects))


@pytest.fixture(scope="module")
def ball_over_floor():
    return _scene()


def _inscribed(geometry, centre, obj=1):
    """Distance from ``centre`` to the nearest face plane of object ``obj``."""
    faces = geometry.faces[geometry.face_object == obj]
    n = geometry.face_normals[geometry.face_object == obj]
    v0 = geometry.vertices[faces[:, 0]]
    return float(np.abs(np.einsum("ij,ij->i", n, v0 - centre)).min())


def _floor_points(n, radius, seed=0):
    """(n, 3) points spread over the disc of ``radius`` on y = 0, denser in the middle."""
    rng = np.random.default_rng(seed)
    rho = radius * rng.random(n)
    phi = 2 * np.pi * rng.random(n)
    return np.stack([rho * np.cos(phi), np.zeros(n), rho * np.sin(phi)], axis=1)


@pytest.mark.parametrize("pcf", [1, 3])
def test_point_light_umbra_is_the_tangent_cone_disc(ball_over_floor, pcf):
    size = 256
    g = ball_over_floor
    centre = np.array([0.0, H_CENTRE, 0.0])
    light = centre + H_LIGHT * UP
    top = H_CENTRE + H_LIGHT        # the light's height over the floor

    def umbra(r):                   # the cone from the light tangent to a sphere of radius r
        return top * r / math.sqrt(H_LIGHT ** 2 - r ** 2)

    r_in = _inscribed(g, centre)
    assert 0.99 < r_in < R_SPHERE
    texel = 2.0 * top / size        # the -y face sees the floor face-on at depth `top`
    margin = (3 + pcf) * texel
    pts = _floor_points(20000, 3 * umbra(R_SPHERE))
    rho = np.hypot(pts[:, 0], pts[:, 2])
    vis = ShadowMaps(g, size, pcf).point(light, pts, np.tile(UP, (len(pts), 1)))
    inside = rho < umbra(r_in) - margin
    outside = rho > umbra(R_SPHERE) + margin
    assert inside.sum() > 1000 and outside.sum() > 1000
    assert (vis[inside] == 0).all(), rho[inside][vis[inside] != 0]
    assert (vis[outside] == 1).all(), rho[outside][vis[outside] != 1]


@pytest.mark.parametrize("pcf", [1, 3])
def test_directional_umbra_is_the_cylinder_ellipse(ball_over_floor, pcf):
    size = 512
    g = ball_over_floor
    tilt = math.radians(60)
    d = np.array([math.sin(tilt), -math.cos(tilt), 0.0])
    centre = np.array([0.0, H_CENTRE, 0.0])
    r_in = _inscribed(g, centre)
    sm = ShadowMaps(g, size, pcf)
    foot = centre + d * (H_CENTRE / math.cos(tilt))      # the sphere's centre along d
    pts = _floor_points(20000, 4 * R_SPHERE / math.cos(tilt)) + foot
    # distance to the shadow cylinder's axis: the ellipse's semi-axes are r and r / cos
    a, b = pts[:, 0] - foot[0], pts[:, 2] - foot[2]
    axis_distance = np.hypot(a * math.cos(tilt), b)
    vis = sm.directional(d, pts, np.tile(UP, (len(pts), 1)))
    texel = sm.stats["lights"][0]["bias"]["texel"]
    margin = (3 + pcf) * texel
    inside = axis_distance < r_in - margin
    outside = axis_distance > R_SPHERE + margin
    assert inside.sum() > 1000 and outside.sum() > 1000
    assert (vis[inside] == 0).all()
    assert (vis[outside] == 1).all()
    # the shadow reaches past r along the tilt (to r / cos), where a disc would not
    reach = (r_in - margin) / math.cos(tilt)
    assert reach > 1.2 * R_SPHERE
    line = foot + np.linspace(1.05 * R_SPHERE, reach, 50)[:, None] * [[1.0, 0.0, 0.0]]
    assert (sm.directional(d, line, np.tile(UP, (50, 1))) == 0).all()


def _grazing_points(angle_deg, n=4000, seed=1):
    """Floor points seen from (0, 1, 0) at up to ``angle_deg`` from the normal."""
    return _floor_points(n, math.tan(math.radians(angle_deg)), seed)


@pytest.mark.parametrize("pcf", [1, 3])
def test_a_lone_plane_is_lit_everywhere_up_to_grazing_light(pcf):
    g = _scene(sphere=False)
    sm = ShadowMaps(g, 256, pcf)
    pts = _grazing_points(80)
    normals = np.tile(UP, (len(pts), 1))
    assert (sm.point([0.0, 1.0, 0.0], pts, normals) == 1).all()
    assert (sm.point([0.3, 0.5, -0.2], pts * 0.5, normals) == 1).all()
    for angle in (0, 45, 80):
        a = math.radians(angle)
        d = [math.sin(a) * 0.6, -math.cos(a), math.sin(a) * 0.8]
        pts = _floor_points(4000, PLANE / 2 - 0.1, seed=angle)
        assert (sm.directional(d, pts, np.tile(UP, (len(pts), 1))) == 1).all(), angle


def test_without_the_slope_term_the_grazing_plane_has_acne():
    """The slope-scaled term is what keeps the plane lit (the test above can fail)."""
    g = _scene(sphere=False)
    sm = ShadowMaps(g, 256, 1)
    pts = _grazing_points(80)
    pts = pts[np.hypot(pts[:, 0], pts[:, 2]) > math.tan(math.radians(60))]
    normals = np.tile(UP, (len(pts), 1))
    entry = sm._cube(np.array([0.0, 1.0, 0.0]))
    sm._draw_faces(np.array([0.0, 1.0, 0.0]), pts)
    out = np.ones(len(pts))
    shadow_map._visible(*entry, pts, normals, 1, 0.0, out)
    assert (out < 1).mean() > 0.05


def _surface_points(geometry, obj, n, seed):
    """Uniform random points on the faces of ``obj``: positions, face and smooth normals."""
    rng = np.random.default_rng(seed)
    ids = np.flatnonzero(geometry.face_object == obj)
    f = rng.choice(ids, n)
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    w = np.stack([1 - u - v, u, v], axis=1)[:, :, None]
    corners = geometry.faces[f]
    pts = (geometry.vertices[corners] * w).sum(axis=1)
    smooth = (geometry.normals[corners] * w).sum(axis=1)
    return pts, geometry.face_normals[f], smooth / np.linalg.norm(smooth, axis=1)[:, None]


@pytest.mark.parametrize("pcf", [1, 3])
def test_a_tessellated_sphere_does_not_shadow_its_lit_side(pcf):
    g = build_geometry(make_scene([{"name": "ball", "smooth": True,
                                    "shape": {"type": "sphere", "subdivisions": 3}}]))
    sm = ShadowMaps(g, 512, pcf)
    pts, face_n, smooth_n = _surface_points(g, 0, 20000, seed=2)
    light = np.array([3.0, 4.0, 2.0])
    to_light = light - pts
    to_light /= np.linalg.norm(to_light, axis=1)[:, None]
    for normals, min_cos in ((face_n, 0.1), (smooth_n, 0.3)):
        lit = np.einsum("ij,ij->i", normals, to_light) > min_cos
        assert lit.sum() > 5000
        assert (sm.point(light, pts[lit], normals[lit]) == 1).all()
    d = np.array([-1.0, -2.0, 0.5]) / math.sqrt(5.25)
    for normals, min_cos in ((face_n, 0.1), (smooth_n, 0.3)):
        lit = -(normals @ d) > min_cos
        assert (sm.directional(d, pts[lit], normals[lit]) == 1).all()
    # and the far side, seen through the sphere, is in its shadow: the map is not empty
    far = -(face_n @ d) < -0.5
    assert (sm.directional(d, pts[far], -face_n[far]) == 0).all()


def _occluded(geometry, points, to_light):
    """(n,) bool: the segment from each point along ``to_light`` ((n, 3), its length the
    distance to the light) meets a triangle, brute force (Moller-Trumbore, numpy)."""
    hit = np.zeros(len(points), bool)
    v = geometry.vertices
    for a, b, c in geometry.faces:
        det, u, w, t = _triangle_hits(points, to_light, v[a], v[b], v[c])
        hit |= (det != 0) & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 1e-9) & (t < 1)
    return hit


@pytest.mark.parametrize("light", ["point", "directional"])
def test_shadows_of_a_tilted_torus_and_a_box_match_shadow_rays(light):
    """Away from shadow edges (shadow rays from four points a few texels around agree)
    the map's answer is the brute-force shadow ray's."""
    g = build_geometry(make_scene([
        {"name": "floor", "shape": {"type": "plane", "size": [12, 12]}},
        {"name": "ring", "shape": {"type": "torus", "major": 1.5, "minor": 0.4,
                                   "segments": 32, "rings": 12},
         "transform": {"rotate": {"axis": [1, 0, 0], "angle": 30}, "translate": [0, 2, 0]}},
        {"name": "box", "shape": {"type": "cube"},
         "transform": {"scale": 0.5, "translate": [2, 1, 1]}}]))
    size = 256
    sm = ShadowMaps(g, size, 1)
    pts = _floor_points(3000, 4.0, seed=3)
    normals = np.tile(UP, (len(pts), 1))
    if light == "point":
        position = np.array([0.5, 5.0, 0.3])
        vis = sm.point(position, pts, normals)
        step = 4 * 2.0 * position[1] / size      # 4 texels of the -y face on the floor
        rays = lambda q: position - q             # noqa: E731
    else:
        d = np.array([0.3, -1.0, 0.2])
        vis = sm.directional(d, pts, normals)
        d /= np.linalg.norm(d)
        step = 4 * sm.stats["lights"][0]["bias"]["texel"] / -d[1]
        rays = lambda q: np.tile(-d * 20.0, (len(q), 1))   # noqa: E731
    shots = [_occluded(g, pts + off, rays(pts + off)) for off in
             ([0, 0, 0], [step, 0, 0], [-step, 0, 0], [0, 0, step], [0, 0, -step])]
    dark, bright = np.logical_and.reduce(shots), ~np.logical_or.reduce(shots)
    assert dark.sum() > 100 and bright.sum() > 1000
    assert (vis[dark] == 0).all() and (vis[bright] == 1).all()


def test_maps_are_kept_per_light_and_reported(ball_over_floor):
    sm = ShadowMaps(ball_over_floor, 64, 2)
    pts = _floor_points(100, 3.0)
    normals = np.tile(UP, (100, 1))
    first = sm.point([0.0, 5.0, 0.0], pts, normals)
    again = sm.point([0.0, 5.0, 0.0], pts, normals)
    sm.point([0.5, 5.0, 0.0], pts, normals)
    sm.directional([0.0, -1.0, 0.0], pts, normals)
    sm.directional([0.0, -2.0, 0.0], pts, normals)      # the same direction
    assert (first == again).all()
    stats = sm.stats
    # floor points within 3 of the axis, lights 5 above: only the -y face is read, and
    # only it is drawn; the directional light has its one map
    assert stats["maps_rendered"] == 1 + 1 + 1
    assert stats["bytes"] == 13 * 64 * 64 * 4      # six faces held per cube
    around = np.array([[9, 5, 0], [-9, 5, 0], [0, 14, 0], [0, -4, 0], [0, 5, 9], [0, 5, -9]],
                      np.float64)
    sm.point([0.0, 5.0, 0.0], around, np.tile(UP, (6, 1)))
    assert sm.stats["maps_rendered"] == 6 + 1 + 1
    assert [r["light"] for r in stats["lights"]] == ["point", "point", "directional"]
    assert stats["lights"][0]["bias"]["texel_per_unit_depth"] == 2.0 / 64
    # pcf 2: lit fractions come in quarters
    assert set(np.unique(first) * 4) <= {0.0, 1.0, 2.0, 3.0, 4.0}


def test_points_facing_away_get_one(ball_over_floor):
    sm = ShadowMaps(ball_over_floor, 64, 1)
    pts = _floor_points(200, 1.0)                        # in the sphere's shadow
    down = np.tile(-UP, (200, 1))
    assert (sm.point([0.0, 5.0, 0.0], pts, down) == 1).all()
    assert (sm.directional([0.0, -1.0, 0.0], pts, down) == 1).all()
    assert (sm.point([0.0, 5.0, 0.0], pts, -down) == 0).all()


@pytest.mark.parametrize("size,pcf,where", [(0, 1, "shadow_map.size"),
                                            (64, 0, "shadow_map.pcf"),
                                            (64, 65, "shadow_map.pcf"),
                                            (64.0, 1, "shadow_map.size")])
def test_bad_sizes_are_refused_by_name(ball_over_floor, size, pcf, where):
    with pytest.raises(RenderlabError, match=rf"^{where}: "):
        ShadowMaps(ball_over_floor, size, pcf)


def test_bad_points_are_refused(ball_over_floor):
    sm = ShadowMaps(ball_over_floor, 16, 1)
    with pytest.raises(RenderlabError, match=r"^shadow_map.point: points and normals"):
        sm.point([0, 5, 0], np.zeros((4, 3)), np.zeros((3, 3)))
    with pytest.raises(RenderlabError, match=r"^shadow_map.directional: .* zero"):
        sm.directional([0, 0, 0], np.zeros((4, 3)), np.zeros((4, 3)))
