"""coopenv.sim.objects and the scene around objects of other sizes: the generated model, the grasp
layouts, the largest team a geometry holds."""

import math
from dataclasses import replace

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.sim import SceneConfig, build_scene
from coopenv.sim.objects import PAPER_OBJECT_SIZE, box_inertia, object_urdf, perimeter_grasps, perimeter_slots
from coopenv.sim.scene import largest_team

BEAM = (1.5, 0.5, 0.02)
TABLE = (1.0, 1.0, 0.02)


def _on_inset_rectangle(points, normals, size, inset):
    a, b = size[0] / 2 - inset, size[1] / 2 - inset
    for (x, y), (nx, ny) in zip(points, normals):
        assert math.hypot(nx, ny) == pytest.approx(1.0)
        if abs(nx) == 1.0:  # a grasp on an x edge: at x = +-a, within the edge
            assert x == pytest.approx(nx * a) and abs(y) <= b + 1e-12
        else:
            assert abs(ny) == 1.0 and y == pytest.approx(ny * b) and abs(x) <= a + 1e-12


@settings(max_examples=60, deadline=None)
@given(length=st.floats(0.4, 3.0), width=st.floats(0.4, 3.0), n_followers=st.integers(0, 9),
       n_leaders=st.integers(0, 3))
def test_perimeter_grasps_lie_on_the_edges_apart_and_even_followers_balance(length, width, n_followers, n_leaders):
    if n_followers + n_leaders < 2:
        return
    size, inset = (length, width, 0.02), 0.03
    points, normals = perimeter_grasps(size, inset, n_followers, n_leaders)
    assert points.shape == normals.shape == (n_followers + n_leaders, 2)
    _on_inset_rectangle(points, normals, size, inset)
    slots, taken = perimeter_slots(n_followers, n_leaders)
    assert len(set(taken.tolist())) == len(taken) and taken.max() < slots  # one robot a slot
    perimeter = 2 * (length + width) - 8 * inset
    gaps = np.linalg.norm(points[:, None] - points[None], axis=-1) + np.eye(len(points)) * 1e9
    # one slot's arc apart, around a corner at worst (the chord at least arc / sqrt 2), or across the object
    assert gaps.min() > 0.99 * min(perimeter / slots / math.sqrt(2), min(length, width) - 2 * inset)
    if n_followers % 2 == 0 and n_followers:  # each follower has one opposite: their lift puts no moment
        np.testing.assert_allclose(points[:n_followers].mean(axis=0), 0.0, atol=1e-9)


def test_the_papers_slab_keeps_its_radial_grasps_bit_for_bit():
    config = SceneConfig()
    assert config.layout == "radial" and config.is_paper_object and config.object_size == PAPER_OBJECT_SIZE
    points, normals = config.grasp_points()
    for angle, point, normal in zip(config.angles(), points, normals):  # the formula before objects had sizes
        c, s = math.cos(angle), math.sin(angle)
        assert point.tolist() == (config.grasp_radius * np.array([c, s, 0.0])).tolist()
        assert normal.tolist() == [c, s]
    assert config.object_file().name == "slab.urdf"  # the bundled model, not a generated one
    assert SceneConfig(object_size=BEAM).layout == "perimeter"


def test_a_generated_object_has_its_size_and_its_centre_of_mass_where_asked(tmp_path, monkeypatch):
    monkeypatch.setenv("COOPENV_CACHE", str(tmp_path))
    com = (0.1, -0.05, 0.0)
    path = object_urdf(BEAM, com)
    assert path.parent == tmp_path / "objects" and object_urdf(BEAM, com) == path  # written once
    scene = build_scene(SceneConfig(n_followers=4, object_size=BEAM, object_com=com, object_mass=0.2))
    try:
        cid, body = scene.world.client_id, scene.payload.body_id
        shape = pb.getCollisionShapeData(body, -1, physicsClientId=cid)[0]
        np.testing.assert_allclose(shape[3], BEAM, atol=1e-9)  # the box's dimensions
        np.testing.assert_allclose(shape[5], -np.array(com), atol=1e-9)  # drawn -com from the frame
        mass, _, inertia = pb.getDynamicsInfo(body, -1, physicsClientId=cid)[:3]
        assert mass == pytest.approx(0.2)
        np.testing.assert_allclose(inertia, box_inertia(BEAM, 0.2), rtol=1e-6)
        points, _ = scene.config.grasp_points()
        for grasp, point in zip(scene.grasps, points):  # each end-effector at its edge's grasp point
            np.testing.assert_allclose(grasp.offset_position, point, atol=1e-5)
        assert abs(points[:, 0] + com[0]).max() == pytest.approx(BEAM[0] / 2 - 0.03)
    finally:
        scene.close()


@pytest.mark.parametrize("size", [BEAM, TABLE])
def test_eight_followers_and_a_leader_fit_the_beam_and_the_table_and_nine_more_do_not(size):
    for n_followers in (2, 4, 6, 8):
        build_scene(SceneConfig(n_followers=n_followers, object_size=size)).close()
    assert largest_team(SceneConfig(object_size=size)) == 9
    with pytest.raises(ValueError) as info:
        build_scene(SceneConfig(n_followers=10, object_size=size))
    message = str(info.value)
    assert "\n" not in message and "overlap" in message
    assert "The largest team that fits is 10 robots (n_followers=9, n_leaders=1); a larger object" in message
    assert f"the {size[0]:g}x{size[1]:g}x0.02 m object, grasps 0.03 m in from the edges" in message


def test_the_papers_slab_holds_four_followers_radially():
    assert largest_team(SceneConfig()) == 4


@pytest.mark.parametrize("field, value, message", [
    ("object_size", (1.0, 0.0, 0.02), "object_size must be 3 positive lengths"),
    ("object_size", (1.0, 1.0), "object_size must be 3 positive lengths"),
    ("object_com", (0.6, 0.0, 0.0), "object_com must be 3 numbers inside the box"),
    ("grasp_layout", "corners", "grasp_layout must be one of"),
    ("grasp_inset", 0.3, "grasp_inset 0.3 leaves no edge on the 0.5x0.5x0.02 m object"),
    ("grasp_radius", 0.3, "grasp_radius 0.3: robot 'leader_0'"),
])
def test_a_bad_object_or_layout_is_refused_naming_its_field(field, value, message):
    extra = {"grasp_layout": "perimeter"} if field == "grasp_inset" else {}
    if field == "grasp_radius":  # outside the box along y only: 0.3 m > 0.25 m
        extra = {"object_size": (0.7, 0.5, 0.02), "grasp_layout": "radial"}
    with pytest.raises(ValueError, match=message):
        SceneConfig(**{field: value, **extra})
    with pytest.raises(ValueError, match="robot_angles: the perimeter layout"):
        SceneConfig(object_size=BEAM, robot_angles=(0.0, 1.0, 2.0))


def test_a_scene_of_another_object_is_rebuilt_not_rearranged():
    scene = build_scene(SceneConfig(object_size=BEAM))
    try:
        assert scene.can_rearrange(replace(scene.config, object_mass=0.1))
        assert not scene.can_rearrange(replace(scene.config, object_size=TABLE))
        assert not scene.can_rearrange(SceneConfig())
    finally:
        scene.close()
