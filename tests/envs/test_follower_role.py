"""The followers' objective in the ParallelEnv: the role term, its signals in ``info`` and the
release phases (coopenv.team.roles, FollowerRoleConfig, ReleaseConfig); the leader agents' cost
(LeaderRoleConfig)."""

import gymnasium as gym
import numpy as np
import pytest

import coopenv
from coopenv.envs import FollowerRoleConfig, LeaderRoleConfig, ReleaseConfig, baseline_policies, termination_reason
from coopenv.spatial import internal_wrenches

ROLE = {"weight": 0.5}


def _episode(penv, seed, follower_action=None, leader_action=None, steps=None):
    """Run an episode (or ``steps`` of it) with fixed follower residuals (default zero: the
    paper's followers) and, for a leader agent, a fixed action; the per-agent returns and the
    last info."""
    obs, _ = penv.reset(seed=seed)
    returns = dict.fromkeys(penv.agents, 0.0)
    infos, k = {}, 0
    while penv.agents and (steps is None or k < steps):
        act = {a: (follower_action if a.startswith("follower") else leader_action) for a in penv.agents}
        act = {a: np.zeros(6) if v is None else v for a, v in act.items()}
        obs, rewards, _, _, infos = penv.step(act)
        for a, r in rewards.items():
            returns[a] += r
        k += 1
    return returns, infos


def test_the_role_term_is_the_followers_alone_and_charges_pushing_down():
    """Followers' rewards = the team reward less the role term; the paper's followers (zero
    residual) are charged little, followers that push the slab down with their whole residual
    much more; the team reward itself is the same for every agent without the term."""
    kwargs = {"task": "reach", "follower_law": "paper"}
    off = coopenv.parallel_env(**kwargs)
    on = coopenv.parallel_env(**kwargs, follower_role=ROLE)
    r_off, _ = _episode(off, 10000, steps=60)
    r_on, info = _episode(on, 10000, steps=60)
    assert r_off["leader_0"] == r_on["leader_0"] == r_off["follower_0"]  # the leader's objective is unchanged
    paper_cost = r_off["follower_0"] - r_on["follower_0"]
    assert 0 < paper_cost < 0.5 * 60 * on.config.control_dt  # below half of the weight x dt per step
    push = np.array([0, 0, -1.0, 0, 0, 0])
    r_push_off, _ = _episode(off, 10000, follower_action=push, steps=60)
    r_push_on, info_push = _episode(on, 10000, follower_action=push, steps=60)
    assert r_push_off["follower_0"] - r_push_on["follower_0"] > 5 * paper_cost
    assert min(info_push["follower_0"]["load_share"]) < 0 < min(info["follower_0"]["load_share"])
    off.close()
    on.close()


def test_info_reports_the_signals_from_the_teams_wrenches():
    penv = coopenv.parallel_env(task="reach", follower_law="paper")
    _, infos = _episode(penv, 10001, steps=40)
    info, sim, ep = infos["follower_0"], penv.episode.sim, penv.episode
    share = ep.mass * sim.config.world.gravity / sim.n_followers
    np.testing.assert_allclose(info["load_share"], sim.wrenches[:2, 2] / share)
    internal = internal_wrenches(sim.grasp_offsets, sim.wrenches)
    assert info["internal_force_N"] == pytest.approx(np.linalg.norm(internal[:, :3]))
    assert info["object_speed"] == pytest.approx(np.linalg.norm(sim.scene.payload.state.v[:3]))
    assert info["object_spin"] == pytest.approx(np.linalg.norm(sim.scene.payload.state.v[3:]))
    assert 0.5 < np.mean(info["load_share"]) < 1.5  # the paper's followers carry the weight
    penv.close()


def test_a_release_phase_idles_the_leader_after_the_horizon():
    """With probability 1 the episode runs on by the drawn window, the leader's action has no
    effect there (a full push changes nothing), the paper's followers bring the slab to rest,
    and the team reward is final."""
    kwargs = {"task": "reach", "follower_law": "paper", "release": {"probability": 1.0, "seconds": (3.0, 3.0)}}
    penv = coopenv.parallel_env(**kwargs)
    penv.reset(seed=10002)
    ep = penv.episode
    assert ep.release_steps == 60 and ep.end_steps == ep.horizon_steps + 60

    def run(leader_after):
        obs, _ = penv.reset(seed=10002)
        lead = baseline_policies(penv)["leader_0"]
        rewards, trace = [], []
        while penv.agents:
            idle = penv.episode.leader_idle
            act = {"follower_0": np.zeros(6), "follower_1": np.zeros(6),
                   "leader_0": leader_after if idle else lead(obs["leader_0"])}
            obs, r, _, _, infos = penv.step(act)
            if idle:
                rewards.append(r["leader_0"])
                trace.append(obs["follower_0"][:12].copy())
        return np.array(rewards), np.array(trace), infos["follower_0"]

    r0, t0, info0 = run(np.zeros(6))
    r1, t1, info1 = run(np.ones(6))
    np.testing.assert_array_equal(t0, t1)
    assert len(r0) == 60 and np.all(r0 == 0.0)
    assert info0["leader_idle"] and info0["robustness_final"] and termination_reason(info0) is None
    assert info0["object_speed"] < 0.01
    penv.close()


def test_release_inside_ppc_and_configs_are_checked():
    penv = coopenv.parallel_env(task="reach", baseline_roles=("leader",),
                                release=ReleaseConfig(probability=1.0, seconds=(2.0, 2.0)))
    returns, infos = _episode(penv, 10000)
    assert infos["follower_0"]["leader_idle"] and termination_reason(infos["follower_0"]) is None
    assert infos["follower_0"]["object_speed"] < 0.01
    penv.close()
    # off by default, and the draw is made only when asked for: the episode is the one it was
    assert coopenv.parallel_env(task="reach").config.release == ReleaseConfig()
    with pytest.raises(ValueError, match="release.probability"):
        ReleaseConfig(probability=1.5)
    with pytest.raises(ValueError, match="release.seconds"):
        ReleaseConfig(seconds=(5.0, 1.0))
    with pytest.raises(ValueError, match="follower_role.rest_speed"):
        FollowerRoleConfig(rest_speed=0.0)
    with pytest.raises(TypeError, match="follower_role"):
        coopenv.parallel_env(follower_role=0.5)
    with pytest.raises(ValueError, match="release phases"):
        gym.make("CoopManipReach-v0", release={"probability": 0.5})


def test_the_leaders_cost_is_its_effort_squeeze_handover_tilt_and_the_motion_it_leaves():
    """A leader agent's reward = the team reward less weight * dt * (effort + squeeze + handover +
    level + rest + spin), each part from what the step did: the force it applied (none while the
    start delay holds it, none while idle), the team's internal force, the force again in the last
    handover_seconds before the horizon, the object's roll and pitch and, while idle, its speed and
    angular speed. The followers' rewards are untouched by it."""
    role = LeaderRoleConfig(weight=0.3, effort=2.0, internal=0.5, handover=1.5, level=0.7, rest=3.0, spin=0.4,
                            internal_scale=4.0, handover_force=0.5, handover_seconds=1.0, level_angle=0.2,
                            rest_speed=0.02, spin_rate=0.05)
    kwargs = {"task": "reach", "follower_action": "damping", "leader_start_delay": 0.3,
              "release": {"probability": 1.0, "seconds": (1.0, 1.0)}}
    on = coopenv.parallel_env(**kwargs, leader_role=role)
    off = coopenv.parallel_env(**kwargs)
    push = np.array([0.1, -0.05, 0.02, 0.05, 0.0, 0.3])  # and moments that roll and turn the slab
    for penv in (on, off):
        penv.reset(seed=10003)
    dt, limit = on.config.control_dt, on.config.leader_force_limit
    horizon = on.episode.task.horizon
    parts = {"effort": 0, "handover": 0, "idle": 0, "tilted": 0, "turning": 0}
    while on.agents:
        t = on.episode.sim.time
        held = t < 0.3
        idle = on.episode.leader_idle
        handing_over = not idle and t > horizon - 1.0 - 1e-6
        act = {a: (push if a == "leader_0" else np.zeros(6)) for a in on.agents}
        _, r_on, _, _, info = on.step(act)
        _, r_off, *_ = off.step(act)
        info = info["leader_0"]
        tilt = float(np.linalg.norm(on.episode.sim.scene.payload.state.eta[:2]))
        spin = float(np.linalg.norm(on.episode.sim.scene.payload.state.v[3:]))
        force = 0.0 if held or idle else float(np.linalg.norm(push[:3])) * limit
        rate = (2.0 * force / limit + 0.5 * info["internal_force_N"] / 4.0
                + (1.5 * force / 0.5 if handing_over else 0.0) + 0.7 * tilt / 0.2
                + (3.0 * info["object_speed"] / 0.02 + 0.4 * spin / 0.05 if idle else 0.0))
        assert r_off["leader_0"] - r_on["leader_0"] == pytest.approx(0.3 * dt * rate, rel=1e-9, abs=1e-12)
        assert r_on["follower_0"] == r_off["follower_0"]
        parts["effort"] += force > 0
        parts["handover"] += handing_over
        parts["idle"] += idle
        parts["tilted"] += tilt > 0.01
        parts["turning"] += idle and spin > 0.005
    # every kind of step was checked: a second of handover and of release at 20 Hz, a tilted slab,
    # one still turning after the release
    assert parts["effort"] > 100 and parts["handover"] == 20 and parts["idle"] == 20 and parts["tilted"] > 20
    assert parts["turning"] > 5
    on.close()
    off.close()


def test_the_leaders_cost_is_off_by_default_and_checked():
    assert coopenv.parallel_env(task="reach").config.leader_role == LeaderRoleConfig()
    assert LeaderRoleConfig().weight == 0.0
    with pytest.raises(ValueError, match="leader_role.internal_scale"):
        LeaderRoleConfig(internal_scale=0.0)
    with pytest.raises(ValueError, match="leader_role.effort"):
        coopenv.parallel_env(leader_role={"weight": 0.1, "effort": -1.0})
    with pytest.raises(ValueError, match="leader_role.handover_force"):
        LeaderRoleConfig(handover_force=0.0)
    with pytest.raises(ValueError, match="leader_role.handover_seconds"):
        LeaderRoleConfig(handover_seconds=-1.0)
    with pytest.raises(ValueError, match="leader_role.handover"):
        LeaderRoleConfig(handover=-0.5)
    with pytest.raises(ValueError, match="leader_role.level_angle"):
        LeaderRoleConfig(level_angle=0.0)
    with pytest.raises(ValueError, match="leader_role.level"):
        LeaderRoleConfig(level=-1.0)
    with pytest.raises(ValueError, match="leader_role.spin_rate"):
        LeaderRoleConfig(spin_rate=0.0)
    with pytest.raises(ValueError, match="leader_role.spin"):
        LeaderRoleConfig(spin=-1.0)
    with pytest.raises(TypeError, match="leader_role"):
        coopenv.parallel_env(leader_role=0.1)
    with pytest.raises(ValueError, match="leader_role.weight"):
        gym.make("CoopManipReach-v0", leader_role={"weight": 0.1})
