"""The paper's controllers in the simulator, over shortened horizons (the full 350 s run is the
script's and the benchmark's)."""

import numpy as np
import pybullet as pb
import pytest

from coopenv.actuation import ActuationConfig
from coopenv.control import AdaptiveStiffnessFollower, FollowerConfig, PrescribedPerformanceLeader
from coopenv.sim import SceneConfig
from coopenv.stl import paper_funnel_schedule
from coopenv.team import TRACE_SIZE, CoopSimulation, SimulationConfig


def run_team(sim, followers, leader, seconds, push=None):
    """Run the team's rollout; returns the object positions and speeds after each step."""
    sim.attach_followers(followers)
    n = int(round(seconds / sim.dt))
    trace = np.empty((sim.steps + n + 1, TRACE_SIZE))
    start = sim.steps
    result = sim.rollout(n, leader=leader, before_step=push, trace=trace)
    assert result.reason is None, result.reason
    rows = trace[start + 1 : start + n + 1]
    return rows[:, 1:4].copy(), np.linalg.norm(rows[:, 7:10], axis=1)


@pytest.mark.slow
def test_paper_scenario_first_70_seconds():
    """Through the first switch: errors inside the paper's funnels, estimates near m_o / N_f."""
    sim = CoopSimulation(SimulationConfig())
    followers = [AdaptiveStiffnessFollower() for _ in range(2)]
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    p, _ = run_team(sim, followers, leader, 70.0)
    sim.close()
    assert leader.violations == 0 and leader.max_ratio < 1.0
    assert np.all(np.abs(p[:, 2] - 0.4) < 0.1)
    np.testing.assert_allclose(p[int(54 * 240)], [1.0, 1.0, 0.4], atol=0.05)  # at the first target by t = 55 s
    assert np.linalg.norm(p[-1, :2] - [0.0, 1.414]) < np.linalg.norm(p[int(55 * 240), :2] - [0.0, 1.414]) - 0.3
    for f in followers:
        assert f.m_hat == pytest.approx(0.025, rel=0.10)


def test_theorem_1_followers_only_come_to_rest_where_released():
    sim = CoopSimulation(SimulationConfig(scene=SceneConfig(n_followers=2, n_leaders=0)))
    followers = [AdaptiveStiffnessFollower() for _ in range(2)]
    slab, cid = sim.scene.payload.body_id, sim.scene.world.client_id
    start = sim.scene.payload.state.p.copy()

    def push(k):  # 15 N along x and 10 N along y on the slab for the first second (the team weighs ~85 kg)
        if k < 240:
            pb.applyExternalForce(slab, -1, [15.0, 10.0, 0.0], [0, 0, 0], pb.LINK_FRAME, physicsClientId=cid)

    p, speed = run_team(sim, followers, None, 40.0, push)
    sim.close()
    released = p[239]
    assert np.linalg.norm(released[:2] - start[:2]) > 0.05  # the push did move it
    at_rest = np.argmax(speed[240:] < 1e-3) + 240
    assert speed[at_rest] < 1e-3 and at_rest < 240 + 30 * 240  # at rest within 30 s of the release
    assert np.all(speed[at_rest + 240 :] < 2e-3)  # and stays
    final = p[-1]
    assert np.linalg.norm(final[:2] - start[:2]) > 0.1  # not back at the start
    assert np.linalg.norm(final - p[at_rest]) < 0.01  # stays where it came to rest
    assert abs(final[2] - 0.4) < 0.02


@pytest.mark.parametrize("effort_scale", [1.0, 1.25])
def test_heavy_slab_is_held(effort_scale):
    """0.5 kg (the arm's rated payload), with followers whose estimate bounds admit its share
    (0.25 kg; the default bound is 0.1 kg). At the URDF's rated 2 N m the followers' wrists
    saturate (J_oi^-T adds the counter-moment p_io x f to the lift) and the leader carries the
    rest; with 25 % more wrist torque the followers' estimates reach m_o / N_f."""
    cfg = SimulationConfig(scene=SceneConfig(object_mass=0.5), actuation=ActuationConfig(effort_scale=effort_scale))
    sim = CoopSimulation(cfg)
    followers = [AdaptiveStiffnessFollower(FollowerConfig(estimate_bounds=(0.0, 0.5))) for _ in range(2)]
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    p, _ = run_team(sim, followers, leader, 25.0)
    sim.close()
    assert leader.violations == 0
    assert np.all(np.abs(p[:, 2] - 0.4) < 0.1)
    for f in followers:
        if effort_scale > 1:
            assert f.m_hat == pytest.approx(0.25, rel=0.10)
        else:
            assert 0.5 * 0.25 < f.m_hat < 1.1 * 0.25


def test_three_followers_share_the_weight():
    sim = CoopSimulation(SimulationConfig(scene=SceneConfig(n_followers=3)))
    followers = [AdaptiveStiffnessFollower() for _ in range(3)]
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    p, _ = run_team(sim, followers, leader, 25.0)
    sim.close()
    assert leader.violations == 0 and np.all(np.abs(p[:, 2] - 0.4) < 0.1)
    for f in followers:
        assert f.m_hat == pytest.approx(0.05 / 3, rel=0.10)


def test_default_followers_keep_their_estimates_bounded_under_a_share_beyond_the_bound():
    """The same 0.5 kg slab with the fixed-projection followers: its share (0.25 kg) lies outside
    their [0, 0.1] kg bounds, where the projection's argument no longer applies. The estimates stay
    inside the bounds whatever happens, and the paper's leader holds the remainder: the slab
    stays up with no funnel violation."""
    sim = CoopSimulation(SimulationConfig(scene=SceneConfig(object_mass=0.5)))
    followers = [AdaptiveStiffnessFollower(FollowerConfig.fixed_projection()) for _ in range(2)]
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    estimates = []
    sim.attach_followers(followers)
    result = sim.rollout(25 * 240, leader=leader, before_step=lambda k: estimates.append(sim.mass_estimates))
    z = sim.scene.payload.state.p[2]
    sim.close()
    assert result.reason is None and leader.violations == 0 and abs(z - 0.4) < 0.1
    estimates = np.array(estimates)
    assert estimates.min() >= 0.0 and estimates.max() <= 0.1
    assert estimates.max() == pytest.approx(0.1)  # the sinking slab drove them to the bound
