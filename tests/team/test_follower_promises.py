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
from coopenv.stl import compile_funnels, parse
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
