"""The settling band of the default followers and the named gain slots of both laws."""

import math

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
)
from coopenv.control.follower import GAIN_SIZE, FollowerGain, FollowerState
from coopenv.control.leader import LEADER_GAIN_SIZE, LeaderGain, pack_leader_gains
from coopenv.spatial import object_to_agent_jacobian, rpy_to_matrix
from coopenv.stl import FunnelSchedule, FunnelSegment


def obs(t, vz=0.0, p=(0.0, 0.0, 0.4), eta=(0.0, 0.0, 0.0), v=None, offset=(0.22, 0.0, 0.0)):
    v = (0.0, 0.0, vz, 0.0, 0.0, 0.0) if v is None else v
    return FOLLOWER_LAYOUT.pack(t=t, p_o=p, eta_o=eta, v_o=v, ee_pos=np.add(p, offset), ee_eta=(0, 0, 0),
                                ee_twist=np.zeros(6), grasp_offset=offset)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-0.05, 0.05), min_size=5, max_size=80), st.floats(0.01, 0.3))
def test_settled_estimate_keeps_m_hat_in_its_band_and_learning_is_13(speeds, share):
    cfg = FollowerConfig(learning_time=0.3)
    f = AdaptiveStiffnessFollower(cfg)
    dt = 0.01
    f.act(obs(0.0))
    # learning: (13) as written until 0.3 s; the object sinks to teach it the share
    t, expected = 0.0, 0.0
    while t + dt < 0.3 - 1e-9:
        t += dt
        vz = -share / (cfg.adaptation_gain * cfg.gravity * 0.25)  # reaches the share in 0.25 s
        f.act(obs(t, vz))
        expected = max(expected - cfg.adaptation_gain * cfg.gravity * vz * dt, 0.0)
        assert f.m_hat == pytest.approx(expected)
        assert f.settled_estimate == pytest.approx(f.m_hat)
    assert f.state[FollowerState.LEARNING] == 1.0  # still moving: the window stays open
    for _ in range(25):  # at rest for 0.25 s: it closes
        t += dt
        f.act(obs(t, 0.0))
    assert f.state[FollowerState.LEARNING] == 0.0
    for vz in speeds:
        t += dt
        c_before = f.settled_estimate
        m_before = f.m_hat
        f.act(obs(t, vz))
        half = cfg.band_fraction * abs(c_before) + cfg.band_floor
        unbanded = m_before - cfg.adaptation_gain * cfg.gravity * vz * dt
        assert max(c_before - half, 0.0) - 1e-12 <= f.m_hat <= c_before + half + 1e-12
        assert f.m_hat == pytest.approx(min(max(unbanded, max(c_before - half, 0.0)), c_before + half))
        # c moves toward m_hat, never past it
        assert min(c_before, f.m_hat) - 1e-12 <= f.settled_estimate <= max(c_before, f.m_hat) + 1e-12


def test_a_long_one_sided_motion_moves_the_banded_estimate_little_and_the_paper_estimate_a_lot():
    banded = AdaptiveStiffnessFollower(FollowerConfig(learning_time=0.0, quiet_time=0.0))  # settled at once
    paper = AdaptiveStiffnessFollower(FollowerConfig.paper_law())
    for f in (banded, paper):
        f.state[0] = 0.1  # a settled share of 0.1 kg
        f.act(obs(0.0))
    t = 0.0
    for _ in range(2000):  # 20 s rising at 5 mm/s: a 10 cm lift
        t += 0.01
        banded.act(obs(t, 0.005))
        paper.act(obs(t, 0.005))
    assert paper.m_hat == pytest.approx(0.1 - 10.0 * 9.81 * 0.1, rel=1e-6)  # Gamma g dz: 9.8 kg
    # the band: at most delta + c's drift (delta 20 s / T_c) below the share
    cfg = banded.config
    assert 0.1 * (1 - cfg.band_fraction * (1 + 20.0 / cfg.settle_time_constant)) - 1e-4 <= banded.m_hat < 0.1


def test_band_fields_are_validated():
    for bad in (dict(band_fraction=-0.1), dict(band_floor=math.nan), dict(learning_time=True),
                dict(settle_time_constant=0.0), dict(initial_estimate=-0.1), dict(quiet_speed=0.0),
                dict(quiet_time=-1.0), dict(max_learning_time=math.inf)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            FollowerConfig(**bad)


def test_every_gain_slot_is_packed_and_every_config_field_reaches_the_law():
    gains = AdaptiveStiffnessFollower.pack_gains(FollowerConfig())
    assert gains.shape == (GAIN_SIZE,) and not np.any(np.isnan(gains))
    assert len(FollowerGain) == 17 and max(FollowerGain) < GAIN_SIZE
    assert not np.any(np.isnan(pack_leader_gains(LeaderConfig()))) and len(pack_leader_gains(LeaderConfig())) == \
        LEADER_GAIN_SIZE == max(LeaderGain) + 1

    def run(cfg, rise=-0.001, steps=300):
        f = AdaptiveStiffnessFollower(cfg)
        out, p = [], np.array([0.0, 0.0, 0.4])
        for k in range(steps):
            t = 0.01 * k
            if t < 1.0:  # a slow drift (4 mm/s), then at rest, then rising and swaying, then at rest
                v = np.array([0.004, 0.0, rise, 0.0, 0.0, 0.0])
            elif t < 1.5 or t >= 3.0:
                v = np.zeros(6)
            else:
                v = np.array([0.01 * math.cos(t), 0.0, 0.003 + 0.01 * math.cos(3 * t), 0.01, 0.0, 0.03])
            p = p + 0.01 * v[:3]
            out.append(f.act(obs(t, p=tuple(p), eta=(0.01 * t, 0.02, 0.03 * t), v=tuple(v))))
        return np.array(out), f.m_hat, f.settled_estimate

    base_cfg = dict(initial_estimate=0.01)
    changes = dict(stiffness=2.0, damping=2.0, adaptation_gain=5.0, set_point_time_constant=0.2, gravity=9.0,
                   initial_estimate=0.02, estimate_bounds=(0.0, 0.012), band_fraction=0.2, band_floor=1e-3,
                   learning_time=2.0, settle_time_constant=0.5, quiet_speed=0.01, quiet_time=0.6,
                   max_learning_time=0.8, settle_speed=0.05, centre_moves_at_rest=True, window_clamped=True)
    # the scenario that reaches each field: the window clamp needs an estimate pushed below zero in
    # the window (a rise of 3 mm/s from 0.01 kg); the centre at rest needs a rest after the window
    scenario = dict(window_clamped=dict(rise=0.003), centre_moves_at_rest=dict(steps=400), settle_speed=dict(steps=400))
    fields = set(FollowerConfig.__dataclass_fields__)
    assert fields == set(changes), "a FollowerConfig field this test does not vary"
    for name, value in changes.items():
        base = run(FollowerConfig(**base_cfg), **scenario.get(name, {}))
        out, m_hat, settled = run(FollowerConfig(**{**base_cfg, name: value}), **scenario.get(name, {}))
        changed = not np.allclose(out, base[0]) or m_hat != base[1] or settled != base[2]
        assert changed, f"{name} does not change the law"


def _leader(cfg):
    seg = FunnelSegment(t_start=0.0, target=(0.3, -0.2, 0.5), gamma_0=1.0, gamma_inf=0.05, decay=0.5)
    return PrescribedPerformanceLeader(FunnelSchedule((seg,), horizon=10.0), cfg)


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.floats(-0.4, 0.4), min_size=3, max_size=3), st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3), st.floats(1.0, 60.0), st.floats(0.1, 6.0),
    st.floats(0.05, 3.0), st.floats(0.05, 8.0), st.floats(0.0, 3.0), st.floats(0.0, 5.0),
)
def test_every_limit_field_bounds_the_ppc_output(dp, v, eta, max_force, max_moment, lift, press, hold, t):
    cfg = LeaderConfig(max_force=max_force, max_moment=max_moment, max_lift_force=lift, max_press_force=press,
                       start_delay=hold)
    leader = _leader(cfg)
    offset = np.array([-0.22, 0.0, 0.0])
    o = obs(t, p=np.add((0.0, 0.0, 0.4), dp), eta=eta, v=v, offset=tuple(offset))
    u = leader.act(o)
    # the object wrench the law clipped: w = J_ol^T u
    J = object_to_agent_jacobian(rpy_to_matrix(np.asarray(eta)) @ offset)
    w = J.T @ u
    assert np.all(np.abs(w[:3]) <= max_force + 1e-9)
    assert np.all(np.abs(w[3:]) <= max_moment + 1e-9)
    up, down = (min(lift, max_force), min(press, max_force))
    assert -down - 1e-9 <= w[2] <= up + 1e-9
    if t < hold:
        np.testing.assert_allclose(u, 0.0, atol=1e-12)


def test_the_band_switches_leave_the_paper_law_alone():
    """centre_moves_at_rest and window_clamped belong to the band: the paper's law (no band) gives
    the same wrenches with either, which is why the paper-law ids kept their version."""
    def run(cfg):
        f, out = AdaptiveStiffnessFollower(cfg), []
        for k in range(400):  # 4 s: past the band's learning window
            t = 0.01 * k
            out.append(f.act(obs(t, vz=0.003 * math.sin(3 * t), p=(0.0, 0.0, 0.4 - 0.001 * math.cos(3 * t)))))
        return np.array(out)

    base = run(FollowerConfig.paper_law(initial_estimate=0.05))
    for switches in (dict(centre_moves_at_rest=True), dict(window_clamped=True)):
        assert np.array_equal(run(FollowerConfig.paper_law(initial_estimate=0.05, **switches)), base)
    assert not np.array_equal(run(FollowerConfig(initial_estimate=0.05)), base)


def test_band_switches_must_be_bools():
    for name in ("centre_moves_at_rest", "window_clamped"):
        with pytest.raises(TypeError, match=name):
            FollowerConfig(**{name: 1})
