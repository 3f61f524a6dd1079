"""The default followers' two promises in the closed loop: they estimate the weight and they let
the leader move the object, and after the leader lets go the object comes to rest (Theorem 1)."""

import numpy as np
import pybullet as pb
import pytest

from coopenv.control import (
    AdaptiveStiffnessFollower,
    FollowerConfig,
    PrescribedPerformanceLeader,
    default_leader_config,
)
from coopenv.envs.config import EnvConfig
from coopenv.sim import SceneConfig
from coopenv.stl import compile_funnels, paper_funnel_schedule, parse
from coopenv.team import PAYLOAD_CAPACITY_KG, TRACE_SIZE, CoopSimulation, SimulationConfig, check_payload
from coopenv.team.capacity import hold_test


def _team(n_followers, mass):
    scene = SceneConfig(n_followers=n_followers, object_mass=mass)
    cfg = FollowerConfig()
    return CoopSimulation(SimulationConfig(scene=scene), followers=[AdaptiveStiffnessFollower(cfg)
                                                                    for _ in range(n_followers)])


def _kinetic_energy(sim):
    """Translational and rotational kinetic energy of every robot link, base and the object (J)."""
    cid, total = sim.scene.world.client_id, 0.0
    bodies = [r.body_id for r in sim.scene.robots] + [sim.scene.payload.body_id]
    for body in bodies:
        for link in range(-1, pb.getNumJoints(body, physicsClientId=cid)):
            info = pb.getDynamicsInfo(body, link, physicsClientId=cid)
            mass, inertia = info[0], np.array(info[2])
            if mass <= 0:
                continue
            if link == -1:
                (_, quat), (lin, ang) = pb.getBasePositionAndOrientation(body, cid), pb.getBaseVelocity(body, cid)
                quat = pb.multiplyTransforms((0, 0, 0), quat, (0, 0, 0), info[4])[1]
            else:
                s = pb.getLinkState(body, link, computeLinkVelocity=1, physicsClientId=cid)
                quat, lin, ang = s[1], s[6], s[7]
            R = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
            w = R.T @ np.array(ang)
            total += 0.5 * mass * float(np.dot(lin, lin)) + 0.5 * float(w @ (inertia * w))
    return total


def _storage(sim, share):
    """V of (15) as the followers store it: kinetic energy, the K_x springs to their set points and
    the estimate errors (gamma_hat_i - gamma_i)^2 / (2 Gamma)."""
    v = _kinetic_energy(sim)
    for i, f in enumerate(sim.followers):
        dx = f.set_point[:3] - sim.observation(i)[1:4]
        v += 0.5 * float(np.dot(dx, dx)) * f.config.stiffness
        v += (f.m_hat - share) ** 2 / (2.0 * f.config.adaptation_gain)
    return v


def test_after_the_leader_lets_go_the_object_comes_to_rest_and_the_stored_energy_does_not_grow():
    mass, nf = 0.2, 3
    sim = _team(nf, mass)
    sim.rollout(240)  # the followers learn the weight
    push = np.array([4.0, -2.0, 0.8, 0.0, 0.0, 0.0])  # the leader drags and lifts for 4 s
    sim.rollout(4 * 240, wrenches=push)
    assert sim.observation(0)[3] - 0.4 > 0.01  # it did lift the slab
    samples = [_storage(sim, mass / nf)]
    for _ in range(40):  # 20 s idle
        result = sim.rollout(120)
        assert result.reason is None
        samples.append(_storage(sim, mass / nf))
    speed = np.linalg.norm(sim.observation(0)[7:10])
    z_before = sim.observation(0)[3]
    sim.rollout(240 * 5)
    drift = abs(sim.observation(0)[3] - z_before)
    errors = sim.mass_estimates / (mass / nf) - 1.0
    sim.close()
    samples = np.array(samples)
    assert speed < 2e-3 and drift < 2e-3, (speed, drift)
    assert samples[-1] < 0.2 * samples[0]
    assert np.all(np.diff(samples) <= 1e-4 + 0.02 * samples[:-1]), np.diff(samples).max()
    assert np.all(np.abs(errors) < 0.1), errors


def test_three_followers_let_the_leader_lift_a_heavier_slab_8_cm_and_keep_its_estimate():
    sim = _team(3, 0.3)
    z = 0.48
    ball = f"(norm(p - [0,0,{z}]) <= 0.03)"
    formula = parse(f"F[0,20]{ball} & G[20,25]{ball}")
    gains = default_leader_config(False, 16.0)
    leader = PrescribedPerformanceLeader(compile_funnels(formula, (0.0, 0.0, 0.4)), gains)
    n = 25 * 240
    trace = np.empty((n + 1, TRACE_SIZE))
    result = sim.rollout(n, leader=leader, trace=trace)
    errors = sim.mass_estimates / 0.1 - 1.0
    sim.close()
    assert result.reason is None
    assert abs(trace[20 * 240, 3] - z) < 0.01  # within 1 cm of the 8 cm at 20 s
    assert formula.robustness(trace[:, 0], {"p": trace[:, 1:4]}) > 0
    assert np.all(np.abs(errors) < 0.1), errors


def test_the_tabulated_capacity_is_held_and_half_again_is_not():
    at = hold_test(3, PAYLOAD_CAPACITY_KG[3], duration=10.0)
    assert at.held and at.max_effort_ratio < 1.0 and abs(at.estimate_error) < 0.1, at
    above = hold_test(3, 1.5 * PAYLOAD_CAPACITY_KG[3], duration=10.0)
    assert not above.held and above.reason == "joint_saturated", above


def test_a_mass_beyond_the_capacity_is_refused_where_it_enters():
    check_payload(PAYLOAD_CAPACITY_KG[2], 2)
    with pytest.raises(ValueError, match=r"object_mass=0\.4 kg is more than 2 followers"):
        EnvConfig(n_followers=2, object_mass=0.4)
    with pytest.raises(ValueError, match="randomization.mass_range"):
        from coopenv.envs.config import RandomizationConfig

        EnvConfig(n_followers=3, randomization=RandomizationConfig(mass_range=(0.1, 0.6)))
    EnvConfig(n_followers=4, object_mass=0.5)


def _leader_pushing(force, start, end):
    """A leader agent's wrench: ``force`` N straight up (down if negative) from ``start`` to ``end`` s."""
    def act(obs):
        return np.array([0.0, 0.0, force if start <= obs[0] < end else 0.0, 0.0, 0.0, 0.0])
    return act


def _push_and_release(cfg, force, start, end, duration):
    """(the slab's speed at ``duration``, the mean estimate's error against m_o / N_f): 2 followers, 0.05 kg."""
    scene = SceneConfig(n_followers=2, object_mass=0.05)
    sim = CoopSimulation(SimulationConfig(scene=scene), followers=[AdaptiveStiffnessFollower(cfg) for _ in range(2)])
    n = int(round(duration / sim.dt))
    trace = np.full((n + 1, TRACE_SIZE), np.nan)
    result = sim.rollout(n, leader=_leader_pushing(force, start, end), trace=trace)
    assert result.reason is None
    error = float((np.mean(sim.mass_estimates) - 0.025) / 0.025)
    sim.close()
    return float(np.linalg.norm(trace[-1, 7:10])), error


def test_a_push_from_the_start_stronger_than_the_weight_is_not_learned_as_weight():
    """A leader that pushes 1.2 N up (more than the 0.49 N slab) from t = 0 for 3 s: the estimate
    goes below zero, so the learning window goes on until the push ends; 7 s after it the slab is at
    rest and the estimate within 3 % of m_o / N_f. The band of release 0.2 closed its window on it
    (the estimate kept at 0) and the slab was still sinking at 4 mm/s: the negative control."""
    speed, error = _push_and_release(FollowerConfig(), 1.2, 0.0, 3.0, 10.0)
    assert speed < 3e-4 and abs(error) < 0.03
    speed, error = _push_and_release(FollowerConfig.band_v02(), 1.2, 0.0, 3.0, 10.0)
    assert speed > 2e-3 and error < -0.9


@pytest.mark.parametrize("force", [0.3, 1.2, -3.0])
def test_a_push_after_the_learning_window_leaves_the_estimate_and_the_slab_comes_to_rest(force):
    """Pushed up or pressed down for 3 s once the weight is learned (from t = 1 s), the banded
    followers hold their estimate (the band: at most delta away, then it springs back) and the
    slab is at rest 10 s after the push: the passivity argument's premise, the share inside the band, holds."""
    speed, error = _push_and_release(FollowerConfig(), force, 1.0, 4.0, 14.0)
    assert speed < 1e-4 and abs(error) < 0.01


def test_a_push_weaker_than_the_weight_from_the_start_is_learned_as_weight_the_premise_broken():
    """What the followers cannot tell apart: a steady 0.3 N up from t = 0 (less than the weight)
    holds the slab at rest exactly as a lighter slab would, so the window learns 0.3 N less weight;
    once the push ends the share lies outside the band, the argument's premise fails, and the slab
    sinks slowly while the band's centre catches up (delta / T_c a second). Leaders that wait for
    the window (the PPC leaders' start_delay, the ParallelEnv's leader_start_delay) avoid it."""
    speed, error = _push_and_release(FollowerConfig(), 0.3, 0.0, 3.0, 12.0)
    assert error < -0.2 and speed > 5e-4


def _lift_and_hold(cfg, cycles=3, reach=5.0, hold=20.0):
    """The followers' mean estimate over m_o / N_f after each of ``cycles`` 1 cm lifts by PPC (3 followers, 0.2 kg)."""
    parts = []
    for k in range(1, cycles + 1):
        ball, t0 = f"(norm(p - [0,0,{0.4 + 0.01 * k:.3f}]) <= 0.01)", (k - 1) * (reach + hold)
        parts += [f"F[{t0 + 0.6:g},{t0 + reach:g}]{ball}", f"G[{t0 + reach:g},{t0 + reach + hold:g}]{ball}"]
    leader = PrescribedPerformanceLeader(compile_funnels(parse(" & ".join(parts)), (0.0, 0.0, 0.4), margin=0.004),
                                         default_leader_config(False, 16.0))
    scene = SceneConfig(n_followers=3, object_mass=0.2)
    sim = CoopSimulation(SimulationConfig(scene=scene), followers=[AdaptiveStiffnessFollower(cfg) for _ in range(3)])
    estimates = []
    for _ in range(cycles):
        assert sim.rollout(int(round((reach + hold) / sim.dt)), leader=leader).reason is None
        estimates.append(float(np.mean(sim.mass_estimates) / (0.2 / 3)))
    assert abs(sim.scene.payload.state.p[2] - (0.4 + 0.01 * cycles)) < 0.002  # each lift was made
    sim.close()
    return estimates


def test_lift_and_hold_cycles_do_not_walk_the_estimate_away():
    """Three 1 cm lifts, each held 20 s: the settled estimate holds while the slab is held at rest,
    so the estimate moves < 0.2 % of the share over the cycles (the band of release 0.2, whose
    centre followed it through every hold: > 0.8 %, ~0.6 % a cycle, the negative control)."""
    new = _lift_and_hold(FollowerConfig())
    old = _lift_and_hold(FollowerConfig.band_v02())
    assert abs(new[-1] - new[0]) < 0.002 and min(new) > 0.95
    assert old[0] - old[-1] > 0.008


def _estimate_against_carried(cfg, n_followers, mass, duration):
    """The paper's run: the worst error (in % of m_o / N_f) of the followers' mean estimate against
    the load they carry, (m_o g - f_lz) / (N_f g) with f_lz the leader's grasp force on the slab,
    sampled every 0.1 s after the learning window (docs/payload_estimate.py's metric)."""
    scene = SceneConfig(n_followers=n_followers, object_mass=mass)
    sim = CoopSimulation(SimulationConfig(scene=scene),
                         followers=[AdaptiveStiffnessFollower(cfg) for _ in range(n_followers)])
    leader = PrescribedPerformanceLeader(paper_funnel_schedule(), default_leader_config(True))
    share, errors = mass / n_followers, []

    def record(s):
        if s.time >= 2.0:
            lift = s.scene.grasps[n_followers].force_on_object()[2]
            carried = (mass * 9.81 - lift) / (n_followers * 9.81)
            errors.append(100.0 * (float(np.mean(s.mass_estimates)) - carried) / share)

    result = sim.rollout(int(duration * 240), leader=leader, record=record, record_every=24)
    sim.close()
    assert result.reason is None
    return float(np.max(np.abs(errors)))


def test_at_capacity_the_estimate_stays_within_5_percent_of_the_load_the_followers_carry():
    """docs/baselines.md's payload table (heavy slabs: worst over the run within 5 %); the fixed
    projection of earlier releases, capped at 0.1 kg, is the negative control."""
    mass = PAYLOAD_CAPACITY_KG[2]
    assert _estimate_against_carried(FollowerConfig(), 2, mass, 12.0) < 5.0
    assert _estimate_against_carried(FollowerConfig.fixed_projection(), 2, mass, 12.0) > 20.0
