"""The ParallelEnv's follower action modes and roles driven inside the env."""

import gymnasium as gym
import numpy as np
import pytest

import coopenv
from coopenv.envs import baseline_leader, baseline_policies, termination_reason


def _run(penv, seed, policies=None):
    obs, _ = penv.reset(seed=seed)
    pol = policies or baseline_policies(penv)
    trace = []
    while penv.agents:
        obs, rewards, terms, truncs, infos = penv.step({a: pol[a](obs[a]) for a in penv.agents})
        trace.append(next(iter(obs.values()))[1:4])
    return infos[penv.possible_agents[0]], np.array(trace)


def test_zero_residuals_are_the_papers_followers_bit_for_bit():
    """Residual actions (the default): the law runs inside at every physics step, so the paper's
    baselines through the ParallelEnv are CoopManipEnv's followers with its PPC leader, exactly."""
    penv = coopenv.parallel_env(task="reach", leader_force_limit=16.0, leader_moment_limit=2.0, follower_law="paper")
    info, p = _run(penv, 10000)
    penv.close()
    env = gym.make("CoopManipReach-v0")
    obs, _ = env.reset(seed=10000)
    lead, q, done = baseline_leader(env), [], False
    while not done:
        obs, _, te, tr, info_env = env.step(lead(obs))
        done = te or tr
        q.append(obs[1:4])
    env.close()
    np.testing.assert_array_equal(p, np.array(q))
    assert info["robustness"] == info_env["robustness"] > 0


@pytest.mark.parametrize("kwargs", [{}, {"baseline_roles": ("leader",)}], ids=["all agents", "PPC inside"])
def test_papers_baselines_meet_reach_tasks_through_the_parallel_env(kwargs):
    penv = coopenv.parallel_env(task="reach", **kwargs)
    for seed in (10000, 10001, 10002):
        info, _ = _run(penv, seed)
        assert termination_reason(info) is None and info["robustness"] > 0, (seed, info)
    penv.close()


def test_roles_inside_the_env_are_not_agents_and_residuals_act():
    penv = coopenv.parallel_env(task="reach", baseline_roles=("leader",))
    assert penv.possible_agents == ["follower_0", "follower_1"]
    obs, _ = penv.reset(seed=3)
    assert set(obs) == {"follower_0", "follower_1"}
    for _ in range(40):  # 2 s: the followers' learning window, in which they are the paper's stiff spring, ends
        obs, *_ = penv.step({a: np.zeros(6) for a in penv.agents})
    z0 = obs["follower_0"][3]
    for _ in range(10):  # both followers push up with their whole residual
        obs, *_ = penv.step({a: np.array([0, 0, 1.0, 0, 0, 0]) for a in penv.agents})
    assert obs["follower_0"][3] > z0 + 0.005
    assert len(penv.state()) == penv.state_space.shape[0]
    penv.close()
    leader_only = coopenv.parallel_env(task="reach", baseline_roles=["follower"])
    assert leader_only.possible_agents == ["leader_0"]


def test_bad_roles_and_actions_are_refused():
    with pytest.raises(ValueError, match="baseline_roles"):
        coopenv.parallel_env(baseline_roles=("pilot",))
    with pytest.raises(ValueError, match="no agent"):
        coopenv.parallel_env(baseline_roles=("follower", "leader"))
    with pytest.raises(ValueError, match="one leader"):
        coopenv.parallel_env(n_leaders=2, baseline_roles=("leader",))
    with pytest.raises(ValueError, match="follower_action"):
        coopenv.parallel_env(follower_action="torque")
    with pytest.raises(ValueError, match="needs the followers' law inside"):
        coopenv.parallel_env(baseline_roles=("leader",), follower_action="wrench")
    with pytest.raises(ValueError, match="CoopManip-v0's leader is the learner"):
        gym.make("CoopManip-v0", baseline_roles=("leader",))


def test_follower_law_per_variant_and_its_validation():
    """Reach and sequence keep the paper's law (their benchmarks' model); lift and the paper task
    use the settling band (the default; their v0 ids the band of release 0.2); a follower_config
    given to the env wins."""
    from coopenv.control import FollowerConfig

    assert gym.make("CoopManipReach-v0").unwrapped.follower_config == FollowerConfig.paper_law()
    assert gym.make("CoopManipSequence-v0").unwrapped.follower_config == FollowerConfig.paper_law()
    assert gym.make("CoopManipLift-v1").unwrapped.follower_config == FollowerConfig()
    assert gym.make("CoopManip-v1").unwrapped.follower_config == FollowerConfig()
    assert gym.make("CoopManipLift-v0").unwrapped.follower_config == FollowerConfig.band_v02()
    assert gym.make("CoopManip-v0").unwrapped.follower_config == FollowerConfig.band_v02()
    assert coopenv.parallel_env(follower_law="paper").follower_config == FollowerConfig.paper_law()
    assert coopenv.parallel_env(follower_law="projected").follower_config == FollowerConfig.fixed_projection()
    mine = FollowerConfig(adaptation_gain=2.0)
    assert gym.make("CoopManipReach-v0", follower_config=mine).unwrapped.follower_config is mine
    with pytest.raises(ValueError, match="follower_law"):
        coopenv.parallel_env(follower_law="stiff")


def _release_run(follower_action, act, seed=10000, seconds=3.0, **kwargs):
    """A reach episode with the PPC leader inside and a release phase of ``seconds``; followers
    act ``act(step)``. Returns the object's positions and speeds while the leader is idle."""
    penv = coopenv.parallel_env(task="reach", baseline_roles=("leader",), follower_action=follower_action,
                                release={"probability": 1.0, "seconds": (seconds, seconds)}, **kwargs)
    obs, _ = penv.reset(seed=seed)
    p, speed, k = [], [], 0
    while penv.agents:
        obs, _, _, _, infos = penv.step({a: act(k) for a in penv.agents})
        k += 1
        if penv.episode.leader_idle or infos["follower_0"]["leader_idle"]:
            p.append(obs["follower_0"][1:4].copy())
            speed.append(infos["follower_0"]["object_speed"])
        assert termination_reason(infos["follower_0"]) is None, infos["follower_0"]
    penv.close()
    return np.array(p), np.array(speed)


def test_zero_damping_actions_are_the_papers_followers_bit_for_bit():
    """follower_action="damping": the zero action keeps the law's own K_v, so the team is the one
    the zero residual gives, exactly; +-1 scale K_v by damping_range, beyond is clipped."""
    zero = lambda k: np.zeros(6)  # noqa: E731
    p_res, _ = _release_run("residual", zero, seconds=1.0)
    p_damp, _ = _release_run("damping", zero, seconds=1.0)
    np.testing.assert_array_equal(p_res, p_damp)
    penv = coopenv.parallel_env(task="reach", follower_action="damping", damping_range=3.0)
    nominal = np.asarray(penv.follower_config.damping, dtype=float)
    np.testing.assert_allclose(penv.damping(np.ones(6)), 3.0 * nominal)
    np.testing.assert_allclose(penv.damping(-5.0 * np.ones(6)), nominal / 3.0)
    np.testing.assert_allclose(penv.damping(np.zeros(6)), nominal)
    with pytest.raises(ValueError, match="follower_0"):
        penv.damping(np.full(6, np.nan), "follower_0")
    with pytest.raises(ValueError, match="damping_range"):
        coopenv.parallel_env(follower_action="damping", damping_range=0.5)
    penv.close()


def test_damping_actions_stay_passive_where_a_small_residual_drifts():
    """The reason for the damping mode: with the leader idle, followers whose damping a policy
    changes at random every step still bring the slab to rest (a positive K_v(t) takes energy
    out, Theorem 1's argument), while a residual of 5 % of an action unit (0.2 N a follower),
    held, drives it on: 1.4 cm/s and still gaining after 4 s."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(2000, 6))
    p, speed = _release_run("damping", lambda k: actions[k], seconds=4.0)
    assert speed[-1] < 0.005 and np.linalg.norm(p[-1] - p[len(p) // 2]) < 0.01, (speed[-1], p[-1] - p[0])
    p_res, speed_res = _release_run("residual", lambda k: np.array([0.05, 0, 0, 0, 0, 0]), seconds=4.0)
    assert speed_res[-1] > 0.01 and p_res[-1, 0] - p_res[len(p_res) // 2, 0] > 0.015, speed_res[-1]


def test_leader_start_delay_holds_leader_agents_while_the_followers_learn():
    """A leader agent pushing down from the first step: with leader_start_delay=0.6 the team
    is the one a zero leader gives for the first 12 steps (0.6 s at 20 Hz) and the followers'
    estimate is the slab's share, not the push; then the push acts."""
    push = np.array([0, 0, -0.2, 0, 0, 0])

    def run(delay, leader_action, steps=20):
        penv = coopenv.parallel_env(task="reach", follower_action="damping", leader_start_delay=delay)
        obs, _ = penv.reset(seed=10000)
        trace = []
        for _ in range(steps):
            obs, _, _, _, infos = penv.step({a: (leader_action if a.startswith("leader") else np.zeros(6))
                                             for a in penv.agents})
            trace.append(obs["follower_0"][1:4].copy())
            if len(trace) == 12:
                share = infos["follower_0"]["load_share"]
        penv.close()
        return np.array(trace), share

    held, share_held = run(0.6, push)
    still, _ = run(0.6, np.zeros(6))
    np.testing.assert_array_equal(held[:12], still[:12])
    assert held[-1, 2] < still[-1, 2] - 1e-3  # the push acts once the delay is over
    _, share_pushed = run(0.0, push)
    assert abs(share_held[0] - 1.0) < 0.1 < abs(share_pushed[0] - 1.0)
    with pytest.raises(ValueError, match="leader_start_delay"):
        coopenv.parallel_env(leader_start_delay=-1.0)
    with pytest.raises(ValueError, match="leader_start_delay"):
        gym.make("CoopManip-v0", leader_start_delay=0.6)


def test_force_only_leader_agents_push_with_the_wrench_s_force_part_bit_for_bit():
    """leader_action="force": a leader agent's action is 3 entries over leader_force_limit, the
    moment held at zero: the team a wrench leader gives with its moment entries zero, exactly. A
    6-entry action is refused naming the agent; the followers' actions are unchanged."""
    push = np.array([0.05, -0.03, 0.02])

    def run(leader_action, action, steps=15):
        penv = coopenv.parallel_env(task="reach", follower_action="damping", leader_action=leader_action)
        obs, _ = penv.reset(seed=10001)
        spaces = {a: penv.action_space(a).shape for a in penv.agents}
        trace = []
        for _ in range(steps):
            obs, *_ = penv.step({a: (action if a.startswith("leader") else np.zeros(6)) for a in penv.agents})
            trace.append(penv.episode.sim.scene.payload.state.p.copy())
        return penv, spaces, np.array(trace)

    force_env, spaces, forced = run("force", push)
    assert spaces == {"follower_0": (6,), "follower_1": (6,), "leader_0": (3,)}
    with pytest.raises(ValueError, match=r"leader_0.*\(3,\)"):
        force_env.step({a: np.zeros(6) for a in force_env.agents})
    force_env.close()
    wrench_env, spaces, wrenched = run("wrench", np.concatenate([push, np.zeros(3)]))
    wrench_env.close()
    assert spaces["leader_0"] == (6,)
    np.testing.assert_array_equal(forced, wrenched)
    assert np.linalg.norm(forced[-1] - forced[0]) > 1e-3  # the push moved the slab
    with pytest.raises(ValueError, match="leader_action"):
        coopenv.parallel_env(leader_action="torque")
    with pytest.raises(ValueError, match="leader_action"):
        gym.make("CoopManip-v0", leader_action="force")


def test_the_ppc_baseline_of_a_force_only_leader_is_its_force_part():
    """baseline_policies under leader_action="force": on every observation of an episode the
    PPC leader's force (22) alone, what the wrench baseline sends as its force; without its
    moment it still meets a held-out reach task."""
    penv = coopenv.parallel_env(task="reach", leader_action="force")
    full = coopenv.parallel_env(task="reach")
    obs, _ = penv.reset(seed=10002)
    full.reset(seed=10002)
    policies = baseline_policies(penv)
    act_full = baseline_policies(full)["leader_0"]  # the same task's PPC, fed the force-only team's observations
    full.close()
    forces = []
    while penv.agents:
        actions = {a: policies[a](obs[a]) for a in penv.agents}
        forces.append(actions["leader_0"])
        np.testing.assert_array_equal(forces[-1], act_full(obs["leader_0"])[:3])
        obs, _, _, _, infos = penv.step(actions)
    penv.close()
    assert np.shape(forces)[1] == 3 and np.abs(forces).max() > 0.05
    info = infos["leader_0"]
    assert termination_reason(info) is None and info["robustness"] > 0, info
