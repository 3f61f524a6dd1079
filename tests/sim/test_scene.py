import numpy as np
import pybullet as pb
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


def _state(scene) -> list:
    """Everything the physics starts from, as pybullet reports it."""
    cid = scene.world.client_id
    out = [pb.getBasePositionAndOrientation(scene.payload.body_id, physicsClientId=cid),
           pb.getBaseVelocity(scene.payload.body_id, physicsClientId=cid),
           pb.getDynamicsInfo(scene.payload.body_id, -1, physicsClientId=cid)[:3]]
    for robot, grasp in zip(scene.robots, scene.grasps):
        out.append([s[:2] for s in pb.getJointStates(robot.body_id, robot.joint_indices, physicsClientId=cid)])
        out.append((tuple(grasp.offset_position), tuple(grasp.offset_quaternion)))
    return out


def _drive(scene, steps: int = 600) -> np.ndarray:
    """Step the grasped team under fixed joint torques; the object's pose and the joints after each step."""
    cid = scene.world.client_id
    rows = []
    for k in range(steps):
        for robot in scene.robots:
            tau = robot.state.gravity + 0.5 * np.sin(0.01 * k + np.arange(robot.n))
            robot.apply_torques(tau)
        scene.world.step()
        scene.update()
        rows.append(np.concatenate([scene.payload.state.packed, scene.team.q.ravel()]))
    assert pb.isConnected(physicsClientId=cid)
    return np.array(rows)


def test_a_rearranged_scene_starts_and_runs_exactly_as_a_new_one():
    """Scene.rearrange (what an env reset does) reuses the loaded bodies; from there the physics
    must be the new build's bit for bit, even after the slab has lain on the floor (contacts)."""
    first = build_scene()
    for grasp in first.grasps:  # grasps too weak to hold: the slab falls onto the floor (contacts)
        grasp.move(grasp.offset_position, grasp.offset_quaternion, max_force=1e-6)
    for _ in range(400):
        first.world.step()
    cid = first.world.client_id
    assert pb.getContactPoints(bodyA=first.payload.body_id, physicsClientId=cid)
    target = SceneConfig(object_mass=0.07, object_pose=(0.1, -0.05, 0.42, 0.0, 0.0, 0.2), grasp_radius=0.21)
    first.rearrange(target)
    fresh = build_scene(target)
    try:
        assert first.config == target and first.world.step_count == 0
        assert _state(first) == _state(fresh)
        np.testing.assert_array_equal(_drive(first), _drive(fresh))
    finally:
        first.close()
        fresh.close()


def test_rearrange_refuses_another_team_and_reports_an_unreachable_pose():
    scene = build_scene()
    try:
        assert not scene.can_rearrange(SceneConfig(n_followers=3))
        with pytest.raises(ValueError, match="n_followers=3"):
            scene.rearrange(SceneConfig(n_followers=3))
        with pytest.raises(ValueError, match="cannot reach"):
            scene.rearrange(SceneConfig(object_pose=(0.0, 0.0, 1.5, 0.0, 0.0, 0.0)))
        scene.grasps[0].remove()  # a torn grasp: the scene is not reused
        assert not scene.can_rearrange(SceneConfig())
        with pytest.raises(ValueError, match="2 of 3 grasps attached"):
            scene.rearrange(SceneConfig())
    finally:
        scene.close()


def test_the_grasps_forces_carry_the_weight_of_a_slab_at_rest():
    """Grasp.force_on_object: its sign and frame. Held still by the paper's followers (and an idle
    leader) the slab's weight is the vertical sum of the grasps' forces, the horizontal sum ~0."""
    from coopenv.control import AdaptiveStiffnessFollower, FollowerConfig
    from coopenv.team import CoopSimulation, SimulationConfig

    mass = 0.2
    sim = CoopSimulation(SimulationConfig(scene=SceneConfig(n_followers=3, object_mass=mass)),
                         followers=[AdaptiveStiffnessFollower(FollowerConfig.paper_law()) for _ in range(3)])
    sim.rollout(2 * 240)
    total = np.sum([g.force_on_object() for g in sim.scene.grasps], axis=0)
    sim.close()
    assert total[2] == pytest.approx(mass * 9.81, rel=0.02), total
    assert np.linalg.norm(total[:2]) < 0.02 * mass * 9.81, total
