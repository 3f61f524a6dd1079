"""The team loop: the batched kernel against per-robot reference computations, and the rollout."""

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.actuation import ActuationConfig, compensated_drag, team_torques
from coopenv.control import FOLLOWER_LAYOUT, AdaptiveStiffnessFollower, PrescribedPerformanceLeader
from coopenv.sim import SceneConfig
from coopenv.spatial import matrix_to_rpy
from coopenv.stl import paper_funnel_schedule
from coopenv.team import TRACE_SIZE, CoopSimulation, SimulationConfig
from tests.reference import reference_torques


@pytest.fixture(scope="module")
def sim():
    s = CoopSimulation(SimulationConfig())
    s.q_grasp = s.scene.team.q.copy()
    yield s
    s.close()


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_batched_torques_equal_the_per_robot_reference(sim, seed, clip):
    """team_torques on random states (q, qd, wrenches, references) == the numpy/LAPACK reference."""
    rng = np.random.default_rng(seed)
    cfg = ActuationConfig(
        clip_torques=clip, base_stiffness=float(rng.uniform(0, 800)), base_damping=float(rng.uniform(0, 300))
    )
    team = sim.scene.team
    N, n = team.q.shape
    Q = sim.q_grasp + rng.normal(0.0, 0.3, (N, n))
    QD = rng.normal(0.0, 1.0, (N, n))
    for robot, q, qd in zip(sim.scene.robots, Q, QD):  # kinematics of the random state
        robot.reset_joints(q, qd)
    W = rng.normal(0.0, 20.0, (N, 6))
    refs = np.column_stack((rng.normal(0.5, 0.1, (N, 3)), rng.uniform(-np.pi, np.pi, N)))
    effort = np.array([r.effort_limits for r in sim.scene.robots])
    drag = np.array([compensated_drag(r, cfg) for r in sim.scene.robots])
    TAU = np.zeros((N, n))
    assert (
        team_torques(
            W,
            team.q,
            team.qd,
            team.ee_pos,
            team.ee_rot,
            team.jacobian,
            team.gravity,
            refs,
            cfg.gain_vector(),
            effort,
            drag,
            clip,
            3,
            TAU,
        )
        == -1
    )
    for i in range(N):
        ref = reference_torques(
            cfg,
            3,
            effort[i],
            refs[i, :3],
            refs[i, 3],
            W[i],
            team.q[i],
            team.qd[i],
            team.ee_pos[i],
            team.ee_rot[i],
            team.jacobian[i],
            team.gravity[i],
            sim.scene.robots[i].joint_damping,
        )
        np.testing.assert_allclose(
            TAU[i], ref, rtol=0, atol=1e-10, err_msg=f"cond {np.linalg.cond(team.jacobian[i]):.3g}"
        )


def test_singular_jacobian_is_reported():
    J = np.zeros((1, 6, 8))
    TAU = np.zeros((1, 8))
    out = team_torques(
        np.zeros((1, 6)),
        np.zeros((1, 8)),
        np.zeros((1, 8)),
        np.zeros((1, 3)),
        np.eye(3)[None],
        J,
        np.zeros((1, 8)),
        np.zeros((1, 4)),
        ActuationConfig(pinv_damping=0.0).gain_vector(),
        np.ones((1, 8)),
        np.zeros((1, 8)),
        True,
        3,
        TAU,
    )
    assert out == 0


def test_kernel_observations_and_laws_equal_the_policies():
    """After some steps: every observation row is the measured state in FOLLOWER_LAYOUT, the
    followers' rows are what AdaptiveStiffnessFollower.act gives on it, the compiled PPC leader's
    row what PrescribedPerformanceLeader.act gives (bit for bit: one compiled law)."""
    inner = [AdaptiveStiffnessFollower() for _ in range(2)]
    sim = CoopSimulation(SimulationConfig(), followers=inner)
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    twins = [AdaptiveStiffnessFollower() for _ in range(2)]
    twin_leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    follower_w, leader_w = [], []

    def record(s):
        obs = [s.observation(i) for i in range(3)]
        follower_w.append((s.follower_wrenches, [f.act(o) for f, o in zip(twins, obs)]))
        leader_w.append(twin_leader.act(obs[2]))

    sim.rollout(240, leader=leader, record=record)
    ps = sim.scene.payload.state
    for i, robot in enumerate(sim.scene.robots):
        o = sim.observation(i)
        L = FOLLOWER_LAYOUT
        assert L.get(o, "t")[0] == pytest.approx(sim.time)
        np.testing.assert_array_equal(L.get(o, "p_o"), ps.p)
        np.testing.assert_array_equal(L.get(o, "v_o"), ps.v)
        np.testing.assert_allclose(L.get(o, "eta_o"), matrix_to_rpy(ps.R), atol=1e-15)
        np.testing.assert_array_equal(L.get(o, "ee_pos"), robot.state.ee_pos)
        np.testing.assert_allclose(L.get(o, "ee_eta"), matrix_to_rpy(robot.state.ee_rot), atol=1e-15)
        np.testing.assert_array_equal(L.get(o, "ee_twist"), robot.state.ee_twist)
        np.testing.assert_array_equal(L.get(o, "grasp_offset"), sim.scene.grasps[i].offset_position)
    for inside, outside in follower_w:
        np.testing.assert_array_equal(inside, np.array(outside))
    assert [f.m_hat for f in inner] == [f.m_hat for f in twins]
    # the leader's wrench of step k is applied at step k; the record sees the state after it
    sim2 = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower() for _ in range(2)])
    compiled = []
    sim2.rollout(
        240,
        leader=PrescribedPerformanceLeader(paper_funnel_schedule()),
        record=lambda s: compiled.append(s.wrenches[2]),
    )
    np.testing.assert_array_equal(np.array(compiled[:-1]), np.array(leader_w[:-1]))
    sim.close()
    sim2.close()


def test_python_leader_gives_the_compiled_rollout():
    """A leader called from Python (any callable) and the compiled PPC give the same trajectory."""
    traces = []
    for wrap in (False, True):
        sim = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower() for _ in range(2)])
        ppc = PrescribedPerformanceLeader(paper_funnel_schedule())
        leader = (lambda obs, ppc=ppc: ppc.act(obs)) if wrap else ppc
        trace = np.zeros((481, TRACE_SIZE))
        assert sim.rollout(480, leader=leader, trace=trace).reason is None
        traces.append(trace)
        sim.close()
    np.testing.assert_array_equal(traces[0], traces[1])
    assert np.linalg.norm(traces[0][-1, 1:3] - traces[0][0, 1:3]) > 0.005  # it did move


def test_rollouts_compose_and_trace_is_the_state(sim):
    """Two rollouts of k steps equal one of 2k; trace rows are [t, p, eta, v] after each step."""
    runs = []
    for split in (False, True):
        s = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower() for _ in range(2)])
        trace = np.zeros((241, TRACE_SIZE))
        if split:
            s.rollout(120, wrenches=[1.0, 0, 0, 0, 0, 0], trace=trace)
            s.rollout(120, wrenches=[1.0, 0, 0, 0, 0, 0], trace=trace)
        else:
            s.rollout(240, wrenches=[1.0, 0, 0, 0, 0, 0], trace=trace)
        np.testing.assert_array_equal(trace[-1, 1:4], s.scene.payload.state.p)
        assert trace[-1, 0] == pytest.approx(1.0)
        runs.append(trace)
        s.close()
    np.testing.assert_array_equal(runs[0], runs[1])


def test_rollout_refuses_bad_input(sim):
    with pytest.raises(ValueError, match="wrenches"):
        sim.rollout(1, wrenches=np.zeros((2, 6)))
    with pytest.raises(ValueError, match="NaN"):
        sim.rollout(1, wrenches=[[np.nan, 0, 0, 0, 0, 0]] * 3)
    with pytest.raises(ValueError, match="steps"):
        sim.rollout(-1)
    with pytest.raises(ValueError, match="trace"):
        sim.rollout(1, trace=np.zeros((4, 3)))
    with pytest.raises(ValueError, match="check_every"):
        sim.rollout(1, check_every=0)
    with pytest.raises(ValueError, match="followers"):
        sim.attach_followers([AdaptiveStiffnessFollower() for _ in range(3)])
    with pytest.raises(TypeError, match="AdaptiveStiffnessFollower"):
        sim.attach_followers(["not a follower"])
    with pytest.raises(TypeError, match="leader"):
        sim.rollout(1, leader=3)


def test_failures_end_the_rollout():
    sim = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower() for _ in range(2)])
    cid, slab = sim.scene.world.client_id, sim.scene.payload.body_id
    # pushed down hard: the object leaves its height band, the rollout stops there
    def down(k):
        pb.applyExternalForce(slab, -1, [0, 0, -800.0], [0, 0, 0], pb.LINK_FRAME, physicsClientId=cid)

    result = sim.rollout(2400, before_step=down)
    assert result.reason in ("object_dropped", "grasp_broken") and result.steps < 2400
    assert sim.health() == result.reason
    sim.close()
    # a non-finite state ends it at once, whatever check_every says
    sim = CoopSimulation(SimulationConfig(scene=SceneConfig(n_followers=2, n_leaders=1)))
    pb.resetBaseVelocity(
        sim.scene.payload.body_id, [float("nan"), 0, 0], [0, 0, 0], physicsClientId=sim.scene.world.client_id
    )
    result = sim.rollout(100, check_every=50)
    assert result.reason == "physics_failed" and result.steps <= 2
    assert not sim.physics_ok()
    sim.close()


def _ppc_run(formula_text, seconds=30.0):
    from coopenv.control import PrescribedPerformanceLeader, default_leader_config
    from coopenv.stl import compile_funnels, parse

    formula = parse(formula_text)
    sim = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower() for _ in range(2)])
    schedule = compile_funnels(formula, (0.0, 0.0, 0.4))
    leader = PrescribedPerformanceLeader(schedule, default_leader_config(False, 16.0, 2.0))
    n = int(round(seconds / sim.dt))
    trace = np.empty((n + 1, TRACE_SIZE))
    result = sim.rollout(n, leader=leader, trace=trace)
    sim.close()
    p = trace[:, 1:4]
    times = trace[:, 0]
    return result, leader, formula.robustness(times, {"p": p}), p


@pytest.mark.parametrize("dz", [0.1, -0.1])
def test_ppc_lifts_and_lowers_the_object_10_cm_with_the_default_followers(dz):
    """A 10 cm height change in 20 s, held for 10 s: met, no funnel violation, not a 'drop'."""
    z = 0.4 + dz
    text = f"F[0,20](norm(p - [0,0,{z:g}]) <= 0.05) & G[20,30](norm(p - [0,0,{z:g}]) <= 0.05)"
    result, leader, rho, p = _ppc_run(text)
    assert result.reason is None, result.reason
    assert leader.violations == 0
    assert rho > 0.0
    assert abs(p[-1, 2] - z) < 0.02


def test_released_grasps_are_a_drop_and_one_lost_grasp_is_a_torn_grasp():
    for released, expected in ((3, "object_dropped"), (1, "grasp_broken")):
        sim = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower() for _ in range(2)])
        sim.rollout(24)
        for g in sim.scene.grasps[:released]:
            g.remove()
        result = sim.rollout(2400)
        assert result.reason == expected, (released, result.reason)
        assert result.steps < 240  # within a second
        sim.close()
