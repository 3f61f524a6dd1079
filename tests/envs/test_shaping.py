"""Reward shaping in the envs: toward the plan's active target on formulas beyond the fragment,
and by the conjuncts' held robustness (coopenv.stl.shaping)."""

import gymnasium as gym
import numpy as np
import pytest

from coopenv.control.observation import ROBUSTNESS_CLIP
from coopenv.envs import termination_reason
from coopenv.stl.shaping import ConjunctPotential


def _rewards(env_id, steps=30, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=10003)
    ep = env.unwrapped.episode
    def sample():  # the payload's arrays are updated in place: keep copies
        return {k: np.array(v, copy=True) for k, v in ep.sample().items()}

    out, trace = [], [(ep.sim.time, sample())]
    a = np.array([0.3, -0.2, 0.0, 0.0, 0.0, 0.0])
    for _ in range(steps):
        _, r, *_ = env.step(a)
        out.append(r)
        trace.append((ep.sim.time, sample()))
    return np.array(out), trace, ep, env


def test_target_potential_follows_the_plans_via_points_beyond_the_fragment():
    plain, trace, ep, env = _rewards("CoopManipAvoid-v0")
    shaped, trace2, ep2, env2 = _rewards("CoopManipAvoid-v0", target_potential=2.0, potential_discount=1.0)
    assert ep2.plan is not None and ep2.plan.via_points > 0  # a detour round the obstacle

    def psi(t, s):
        return -2.0 * np.linalg.norm(s["p"] - ep2.schedule.target(t))

    expected = [psi(*trace2[k + 1]) - psi(*trace2[k]) for k in range(len(shaped))]
    np.testing.assert_allclose(shaped - plain, expected, atol=1e-9)
    env.close()
    env2.close()


def test_conjunct_potential_adds_each_conjuncts_change():
    plain, _, _, env = _rewards("CoopManipUntil-v0")
    shaped, trace, ep, env2 = _rewards("CoopManipUntil-v0", conjunct_potential=0.5, potential_discount=0.99)
    ref = ConjunctPotential(ep.task.formula, ep.config.control_dt, 0.5, 0.99, ROBUSTNESS_CLIP)
    ref.reset(trace[0][1])
    expected = [ref.step(s) for _, s in trace[1:]]
    np.testing.assert_allclose(shaped - plain, expected, atol=1e-9)
    env.close()
    env2.close()


def test_target_potential_needs_a_sound_plan():
    with pytest.raises(ValueError, match="target_potential needs a task with a sound plan"):
        gym.make("CoopManip-v0", task="F[0,10](v[0] >= 0.1)", target_potential=1.0).reset(seed=0)


def test_horizon_is_terminal_for_a_learner_and_failures_stay_terminations():
    from coopenv.envs.wrappers import HorizonIsTerminal

    env = HorizonIsTerminal(gym.make("CoopManipReach-v0"))
    env.reset(seed=10000)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(6))
        done, steps = terminated or truncated, steps + 1
    assert terminated and not truncated and info["truncated_by_horizon"] and termination_reason(info) is None
    assert steps == env.unwrapped.episode.horizon_steps
    env.close()
