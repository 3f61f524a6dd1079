import numpy as np
import pytest

from coopenv import spatial
from coopenv.actuation import ActuationConfig, Actuator
from coopenv.sim import build_scene
from tests.conftest import hold_wrenches


def run(scene, actuators, wrench_fn, steps, record=None):
    for k in range(steps):
        for i, a in enumerate(actuators):
            a.apply(wrench_fn(k, i))
        scene.world.step()
        scene.update()
        if record is not None:
            record(k)


def test_holding_the_slab(scene):
    """Followers lift m_o g / N_f each: the slab drifts < 2 cm and tilts < 2 deg over 10 s."""
    acts = [Actuator(r) for r in scene.robots]
    hold = hold_wrenches(scene)
    p0 = scene.payload.state.p.copy()
    worst = {"drift": 0.0, "tilt": 0.0, "grasp": 0.0}

    def record(k):
        ps = scene.payload.state
        assert np.all(np.isfinite(ps.p)) and np.all(np.isfinite(ps.v))
        worst["drift"] = max(worst["drift"], float(np.linalg.norm(ps.p - p0)))
        tilt = np.degrees(np.arccos(np.clip(ps.R[2, 2], -1, 1)))
        worst["tilt"] = max(worst["tilt"], float(tilt))
        worst["grasp"] = max(worst["grasp"], max(g.error()[0] for g in scene.grasps))

    run(scene, acts, lambda k, i: hold[i], 2400, record)
    assert worst["drift"] < 0.02
    assert worst["tilt"] < 2.0
    assert worst["grasp"] < 1e-3  # no constraint blow-up


def test_following_a_leader_push(scene):
    """A few newtons on the leader for a few seconds moves the slab >= 0.5 m; bases follow."""
    acts = [Actuator(r) for r in scene.robots]
    hold = hold_wrenches(scene)
    nf = scene.config.n_followers
    p0 = scene.payload.state.p.copy()
    push = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    worst_drift = np.zeros(len(acts))
    base0 = np.array([r.state.q[:2] for r in scene.robots])

    def wrench(k, i):
        if i < nf:
            return hold[i]
        return push if k < 4 * 240 else np.zeros(6)

    def record(k):
        nonlocal worst_drift
        worst_drift = np.maximum(worst_drift, [np.linalg.norm(a.base_drift()[:3]) for a in acts])

    run(scene, acts, wrench, 6 * 240, record)
    moved = scene.payload.state.p - p0
    assert moved[0] > 0.5
    assert abs(moved[2]) < 0.02
    assert np.all(worst_drift < 0.10)
    base_moved = np.array([r.state.q[:2] for r in scene.robots]) - base0
    assert np.all(base_moved[:, 0] > 0.4)  # every base travelled with the slab


def test_grasp_point_twist_is_J_oi_times_object_twist(scene):
    """Rigid grasps: each end-effector moves with J_oi v_o while the slab is pushed around."""
    acts = [Actuator(r) for r in scene.robots]
    hold = hold_wrenches(scene)
    nf = scene.config.n_followers
    push = np.array([3.0, -2.0, 0.0, 0.0, 0.0, 0.3])
    run(scene, acts, lambda k, i: hold[i] if i < nf else push, 480)
    ps = scene.payload.state
    assert np.linalg.norm(ps.v) > 0.05
    for robot, grasp in zip(scene.robots, scene.grasps):
        expected = spatial.object_to_agent_jacobian(grasp.offset_world(ps.R)) @ ps.v
        np.testing.assert_allclose(robot.state.ee_twist, expected, atol=2e-3)


def test_torques_are_clipped_and_bad_wrenches_rejected(scene):
    act = Actuator(scene.robots[0])
    tau = act.torques([0, 0, 1e4, 0, 0, 0])
    assert np.all(np.abs(tau) <= scene.robots[0].effort_limits + 1e-12)
    assert np.any(np.isclose(np.abs(tau), scene.robots[0].effort_limits))
    unclipped = Actuator(scene.robots[0], ActuationConfig(clip_torques=False)).torques([0, 0, 1e4, 0, 0, 0])
    assert np.any(np.abs(unclipped) > scene.robots[0].effort_limits)
    with pytest.raises(ValueError, match="follower_0"):
        act.torques([np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="shape"):
        act.torques([0, 0, 0])
    with pytest.raises(ValueError, match="base_stiffness"):
        ActuationConfig(base_stiffness=-1.0)


def test_null_space_base_term_does_not_push_the_end_effector(scene):
    """J (I - J^+ J) tau_b = 0: the base term exerts no end-effector wrench (statically)."""
    robot = scene.robots[0]
    act = Actuator(robot, ActuationConfig(clip_torques=False))
    q = robot.state.q.copy()
    q[4] += 0.05  # shoulder moved: the end-effector drifted in the base frame, the base term acts
    robot.reset_joints(q)
    tau = act.torques(np.zeros(6)) - robot.state.gravity
    assert np.linalg.norm(act.base_torque(robot.state)) > 1.0
    J = robot.state.jacobian
    # the wrench this torque could balance at the end-effector: (J J^T)^-1 J tau
    np.testing.assert_allclose(np.linalg.solve(J @ J.T, J @ tau), 0.0, atol=1e-6)


def test_two_worlds_in_one_process_are_isolated():
    """Stepping two worlds alternately gives the same trajectories as each alone."""

    def trajectory(scene, push, steps=240):
        acts = [Actuator(r) for r in scene.robots]
        hold = hold_wrenches(scene)
        out = []
        for _ in range(steps):
            for i, a in enumerate(acts):
                a.apply(hold[i] if i < 2 else push)
            scene.world.step()
            scene.update()
            out.append(scene.payload.state.p.copy())
            yield out[-1]

    pa, pb_ = np.array([4.0, 0, 0, 0, 0, 0]), np.array([0, -3.0, 0, 0, 0, 0])
    alone_a = np.array(list(trajectory(s := build_scene(), pa)))
    s.close()
    alone_b = np.array(list(trajectory(s := build_scene(), pb_)))
    s.close()
    sa, sb = build_scene(), build_scene()
    ga, gb = trajectory(sa, pa), trajectory(sb, pb_)
    inter_a, inter_b = [], []
    for xa, xb in zip(ga, gb):
        inter_a.append(xa)
        inter_b.append(xb)
    sa.close()
    sb.close()
    np.testing.assert_array_equal(np.array(inter_a), alone_a)
    np.testing.assert_array_equal(np.array(inter_b), alone_b)
    assert np.linalg.norm(alone_a[-1] - alone_b[-1]) > 0.01
