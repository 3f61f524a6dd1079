import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.control import (
    FOLLOWER_LAYOUT,
    AdaptiveStiffnessFollower,
    FollowerConfig,
    LeaderConfig,
    PrescribedPerformanceLeader,
    performance_transform,
)
from coopenv.spatial import object_to_agent_jacobian, rpy_to_matrix
from coopenv.stl import FunnelSchedule, FunnelSegment


def obs(t=0.0, p=(0, 0, 0.4), eta=(0, 0, 0), v=(0, 0, 0, 0, 0, 0), offset=(0.22, 0, 0)):
    return FOLLOWER_LAYOUT.pack(
        t=t,
        p_o=p,
        eta_o=eta,
        v_o=v,
        ee_pos=np.add(p, offset),
        ee_eta=(0, 0, 0),
        ee_twist=np.zeros(6),
        grasp_offset=offset,
    )


def test_estimate_grows_while_the_object_sinks():
    f = AdaptiveStiffnessFollower(FollowerConfig(adaptation_gain=2.0))
    f.act(obs(0.0))
    f.act(obs(0.1, v=(0, 0, -0.05, 0, 0, 0)))
    assert f.m_hat == pytest.approx(2.0 * 9.81 * 0.05 * 0.1)
    f.act(obs(0.2, v=(0, 0, 0.05, 0, 0, 0)))
    assert f.m_hat == pytest.approx(0.0, abs=1e-12)


def test_follower_wrench_produces_its_object_wrench():
    """J_oi^T u_fi = Y_o m_hat + J_or^-T K_x dx - K_v v_o: a pure lift at the centre when at rest."""
    f = AdaptiveStiffnessFollower(FollowerConfig(initial_estimate=0.03))
    eta = (0.1, -0.2, 0.3)
    u = f.act(obs(0.0, eta=eta, offset=(0.22, 0.0, 0.0)))
    p_io = rpy_to_matrix(eta) @ [0.22, 0.0, 0.0]
    w = object_to_agent_jacobian(p_io).T @ u
    np.testing.assert_allclose(w, [0, 0, 0.03 * 9.81, 0, 0, 0], atol=1e-12)


def test_set_point_is_a_moving_average_and_damping_opposes_motion():
    cfg = FollowerConfig(set_point_time_constant=0.5, stiffness=2.0, damping=3.0)
    f = AdaptiveStiffnessFollower(cfg)
    f.act(obs(0.0, p=(0, 0, 0.4)))
    u = f.act(obs(0.5, p=(1.0, 0, 0.4), v=(0.2, 0, 0, 0, 0, 0)))
    alpha = 1 - np.exp(-1.0)
    np.testing.assert_allclose(f.set_point[:3], [alpha, 0, 0.4])
    # spring pulls back towards the set point, damping against the velocity
    assert u[0] == pytest.approx(2.0 * (alpha - 1.0) - 3.0 * 0.2)


def test_follower_rejects_bad_observations():
    f = AdaptiveStiffnessFollower()
    with pytest.raises(ValueError, match="shape"):
        f.act(np.zeros(5))
    bad = obs()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        f.act(bad)
    with pytest.raises(ValueError, match="adaptation_gain"):
        FollowerConfig(adaptation_gain=0.0)


@settings(max_examples=200)
@given(st.lists(st.floats(-50, 50, allow_nan=False), min_size=6, max_size=6))
def test_performance_transform_is_finite_and_flags_violations(xi):
    xi = np.array(xi)
    eps, r, bad = performance_transform(xi, 1e-3)
    assert np.all(np.isfinite(eps)) and np.all(np.isfinite(r)) and np.all(r >= 2.0)
    np.testing.assert_array_equal(bad, np.abs(xi) >= 1.0)
    assert np.all(np.sign(eps[np.abs(xi) > 1e-12]) == np.sign(xi[np.abs(xi) > 1e-12]))


def _one_segment(target=(1.0, 0.0, 0.4), g0=2.0, ginf=0.5, decay=0.5):
    return FunnelSchedule((FunnelSegment(0.0, target, g0, ginf, decay),), 20.0)


def test_leader_pushes_towards_the_target_and_stays_finite_outside_its_funnel():
    lead = PrescribedPerformanceLeader(_one_segment(), LeaderConfig(start_delay=0.0))  # (22) from t = 0
    u = lead.act(obs(0.0, p=(0, 0, 0.4), offset=(0, 0.22, 0)))
    assert u[0] > 0 and abs(u[1]) < 1e-9 and lead.violations == 0
    # far outside the funnel: finite, saturated, counted
    u = lead.act(obs(10.0, p=(-5.0, 0, 0.4), offset=(0, 0.22, 0)))
    assert np.all(np.isfinite(u)) and lead.violations == 1 and lead.max_ratio > 1
    assert abs(u[0]) <= LeaderConfig().max_force + 1e-9


def test_leader_takes_the_schedule_as_a_value():
    a = _one_segment(target=(1.0, 0.0, 0.4))
    b = _one_segment(target=(-1.0, 0.0, 0.4))
    now = LeaderConfig(start_delay=0.0)  # (22) from t = 0
    ua = PrescribedPerformanceLeader(a, now).act(obs(0.0))
    ub = PrescribedPerformanceLeader(b, now).act(obs(0.0))
    assert ua[0] > 0 > ub[0]
    with pytest.raises(TypeError, match="FunnelSchedule"):
        PrescribedPerformanceLeader(schedule=[(0, (1, 0, 0))])
    with pytest.raises(ValueError, match="c2"):
        LeaderConfig(c2=-1.0)


def test_baselines_take_follower_and_leader_observations_by_default():
    """With the default layout, the PPC leader and the follower act on an environment's leader
    observation (LEADER_LAYOUT) as on a FOLLOWER_LAYOUT one: the fields they read are shared."""
    from coopenv.control import LEADER_LAYOUT

    short = obs(1.0, p=(0.1, 0.0, 0.4))
    long = np.concatenate((short, np.zeros(LEADER_LAYOUT.size - FOLLOWER_LAYOUT.size)))
    for make in (lambda: PrescribedPerformanceLeader(_one_segment()), AdaptiveStiffnessFollower):
        np.testing.assert_array_equal(make().act(short), make().act(long))
    lead = PrescribedPerformanceLeader(_one_segment())
    assert lead.eta_d is None
    lead.act(obs(0.0, eta=(0.0, 0.1, 0.2)))
    np.testing.assert_allclose(lead.eta_d, [0.0, 0.1, 0.2])
    with pytest.raises(ValueError, match="36"):
        lead.act(np.zeros(30))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-0.3, 0.3), min_size=1, max_size=60), st.floats(0.1, 20.0))
def test_projected_estimate_stays_in_its_bounds_and_the_paper_law_does_not(vz, gain):
    """(13) with projection: the estimate never leaves [low, high]; inside them it is (13) itself.
    The paper's law integrates -Gamma g v_z without bound."""
    projected = AdaptiveStiffnessFollower(FollowerConfig.fixed_projection(adaptation_gain=gain))
    paper = AdaptiveStiffnessFollower(FollowerConfig.paper_law(adaptation_gain=gain))
    projected.act(obs(0.0))
    paper.act(obs(0.0))
    expected = 0.0
    for k, v in enumerate(vz, start=1):
        before = projected.m_hat
        projected.act(obs(0.05 * k, v=(0, 0, v, 0, 0, 0)))
        paper.act(obs(0.05 * k, v=(0, 0, v, 0, 0, 0)))
        expected -= gain * 9.81 * v * 0.05
        assert 0.0 <= projected.m_hat <= 0.1
        assert projected.m_hat == pytest.approx(min(max(before - gain * 9.81 * v * 0.05, 0.0), 0.1), abs=1e-12)
    assert paper.m_hat == pytest.approx(expected, abs=1e-9)


def test_estimate_bounds_are_checked():
    with pytest.raises(ValueError, match="estimate_bounds"):
        FollowerConfig(estimate_bounds=(0.2, 0.1))
    with pytest.raises(ValueError, match="estimate_bounds"):
        FollowerConfig(estimate_bounds=(0.0, float("inf")))
    with pytest.raises(ValueError, match="initial_estimate"):
        FollowerConfig.fixed_projection(initial_estimate=0.5)  # outside (0, 0.1)
    assert FollowerConfig.paper_law().estimate_bounds is None
    assert FollowerConfig.paper_law(initial_estimate=0.5).initial_estimate == 0.5
