"""SuperSuit + Stable-Baselines3 parameter sharing on the ParallelEnv: one SB3 policy for every
agent, each agent a row of one vectorised env.

SuperSuit's ``pettingzoo_env_to_vec_env_v1`` needs every agent to have the same spaces. Two
teams have them:

* **followers only** (``roles="follower"``): the PPC leader runs inside
  (``baseline_roles=("leader",)``), the N_f followers are the agents, with one observation
  (FOLLOWER_LAYOUT, 28) and one action (the residual wrench, 6) each. Nothing is padded; a follower
  tells itself from the others by its ``grasp_offset`` in its own observation.
* **the whole team** (``roles="team"``): followers (28, 6) and the leader (36, 6) differ in their
  observation, so ``pad_observations_v0`` pads the followers' with zeros to 36 and
  ``agent_indicator_v0`` appends a one-hot of the agent's kind (follower, leader: 2 entries), so
  the shared policy knows which role it is playing; the actions are already one space
  (``pad_action_space_v0`` would pad a force-only leader's).

Then ``concat_vec_envs_v1(..., base_class="stable_baselines3")`` makes an SB3 ``VecEnv`` of
``n_envs`` copies x agents rows; ``PPO("MlpPolicy", venv)`` learns one policy for them all.
"""

from __future__ import annotations

from coopenv.extras import require

__all__ = ["ROLES", "shared_policy_vec_env"]

#: the teams :func:`shared_policy_vec_env` makes
ROLES = ("follower", "team")


def shared_policy_vec_env(roles: str = "follower", n_envs: int = 1, **env_kwargs):
    """An SB3 VecEnv whose rows are the agents of ``n_envs`` ParallelEnvs (``coopenv.parallel_env(
    **env_kwargs)``), through SuperSuit (module docstring); ``roles``: ``"follower"`` or ``"team"``."""
    require("supersuit", purpose="parameter sharing over the ParallelEnv's agents")
    import supersuit as ss

    import coopenv

    if roles not in ROLES:
        raise ValueError(f"roles must be one of {ROLES}, got {roles!r}")
    kwargs = dict(env_kwargs)
    if roles == "follower":
        if kwargs.get("n_followers", 2) < 1:
            raise ValueError("roles='follower': the team needs at least one follower")
        kwargs["baseline_roles"] = ("leader",)
    elif kwargs.get("baseline_roles"):
        raise ValueError(f"roles='team': every robot is an agent, got baseline_roles={kwargs['baseline_roles']!r}")
    penv = coopenv.parallel_env(**kwargs)
    if roles == "team":
        penv = ss.agent_indicator_v0(ss.pad_action_space_v0(ss.pad_observations_v0(penv)), type_only=True)
    vec = ss.pettingzoo_env_to_vec_env_v1(penv)
    venv = ss.concat_vec_envs_v1(vec, n_envs, num_cpus=0, base_class="stable_baselines3")
    _seedable(venv.venv)
    return venv


def _seedable(concat) -> None:
    """Give SuperSuit's ConcatVecEnv the ``seed(seed)`` SB3 calls when an algorithm has a seed
    (SuperSuit 3.11 has none: ``AttributeError: 'ConcatVecEnv' object has no attribute 'seed'``):
    the next reset is seeded with it."""
    if hasattr(concat, "seed"):
        return
    reset = concat.reset
    pending: dict = {}

    def seed(seed=None):
        pending["seed"] = seed
        return [seed] * concat.num_envs

    def seeded_reset(seed=None, options=None):
        return reset(seed=pending.pop("seed", None) if seed is None else seed, options=options)

    concat.seed, concat.reset = seed, seeded_reset
