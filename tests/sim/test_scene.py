import numpy as np
import pytest

from coopenv.sim import SceneConfig, WorldConfig, build_scene


def test_default_scene_matches_the_paper(scene):
    assert scene.names == ["follower_0", "follower_1", "leader_0"]
    np.testing.assert_allclose(scene.payload.state.x, [0, 0, 0.4, 0, 0, 0], atol=1e-9)
    assert scene.payload.mass == pytest.approx(0.05)
    for robot, grasp in zip(scene.robots, scene.grasps):
        pos_err, rot_err = grasp.error()
        assert pos_err < 2e-5 and rot_err < 2e-5
        q = robot.state.q
        assert np.all(q[3:] >= robot.lower_limits[3:]) and np.all(q[3:] <= robot.upper_limits[3:])
        # each robot stands outside the slab, facing it
        assert np.linalg.norm(q[:2]) > 0.5


def test_followers_are_placed_symmetrically(scene):
    """Equal lifting forces at the followers' grasps put no moment on the slab."""
    offsets = [g.offset_position for g in scene.grasps[: scene.config.n_followers]]
    np.testing.assert_allclose(np.mean(offsets, axis=0), 0.0, atol=1e-6)


def test_payload_mass_is_settable(scene):
    scene.payload.set_mass(0.5)
    assert scene.payload.mass == 0.5
    with pytest.raises(ValueError, match="mass"):
        scene.payload.set_mass(-1.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(object_mass=0.0), "object_mass"),
        (dict(object_mass=-0.1), "object_mass"),
        (dict(object_mass=float("nan")), "object_mass"),
        (dict(n_followers=1, n_leaders=0), "at least two robots"),
        (dict(n_followers=2, n_leaders=-1), "n_leaders"),
        (dict(robot_urdf="/nonexistent/youbot.urdf"), "robot_urdf"),
        (dict(object_urdf="/nonexistent/slab.urdf"), "object_urdf"),
        (dict(object_pose=(0, 0, 0.4, 0, 0)), "object_pose"),
        (dict(robot_angles=(0.0, 1.0)), "robot_angles"),
    ],
)
def test_bad_config_raises_at_construction(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SceneConfig(**kwargs)


@pytest.mark.parametrize("pose", [(0, 0, 1.2, 0, 0, 0), (0, 0, 0.05, 0, 0, 0)])
def test_unreachable_scene_raises(pose):
    with pytest.raises(ValueError, match="cannot reach"):
        build_scene(SceneConfig(object_pose=pose))


@pytest.mark.parametrize("nf, nl", [(3, 1), (2, 2), (2, 0)])
def test_other_team_sizes_build(nf, nl):
    s = build_scene(SceneConfig(n_followers=nf, n_leaders=nl))
    try:
        assert len(s.robots) == nf + nl
        assert all(g.error()[0] < 2e-5 for g in s.grasps)
    finally:
        s.close()


def test_tilted_and_displaced_start_builds():
    s = build_scene(SceneConfig(object_pose=(0.5, -0.3, 0.42, 0.05, -0.04, 0.7)))
    try:
        np.testing.assert_allclose(s.payload.state.x, [0.5, -0.3, 0.42, 0.05, -0.04, 0.7], atol=1e-6)
        assert all(g.error()[0] < 2e-5 for g in s.grasps)
    finally:
        s.close()


def test_world_closes_its_client():
    s = build_scene(world_config=WorldConfig())
    cid = s.world.client_id
    s.close()
    import pybullet as pb

    assert not pb.isConnected(physicsClientId=cid)
    assert not s.world.connected
    s.close()  # idempotent


def test_a_team_too_large_for_the_object_is_refused_with_the_largest_that_fits():
    with pytest.raises(ValueError, match=r"overlap.*largest team that fits is 5 robots \(n_followers=4, n_leaders=1\)"):
        build_scene(SceneConfig(n_followers=6))
    build_scene(SceneConfig(n_followers=4)).close()  # that one does fit
