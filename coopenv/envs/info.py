"""What the environments' ``info`` dicts hold: numbers only, the same keys at reset and at every
step, so that array libraries (TorchRL's PettingZoo and Gym wrappers, vectorised envs) can stack
them. Strings live on the episode (``env.unwrapped.episode.task.text``,
``episode.termination_reason``); a termination's reason is coded (:func:`termination_reason`
decodes it).
"""

from __future__ import annotations

from collections.abc import Mapping

from ..team.kernel import TERMINATION_REASONS

__all__ = ["INFO_KEYS", "TEAM_INFO_KEYS", "ESTIMATE_INFO_KEYS", "TERMINATION_REASONS", "termination_code",
           "termination_reason", "info_table"]

#: Every env's keys: (meaning, type and shape). ``termination`` codes :data:`TERMINATION_REASONS`.
INFO_KEYS = {
    "t": "simulated time (s), float",
    "termination": "0 while running or at a truncation; else 1 + the index of the failure in "
                   "TERMINATION_REASONS (termination_reason(info) gives its name), int",
    "truncated_by_horizon": "the task's horizon (or its release phase) was reached, bool",
    "leader_idle": "the leader holds zero: the release phase after the horizon, bool",
    "robustness": "the task's robustness so far (the online monitor's value), float",
    "robustness_interval": "the monitor's [lower, upper] bounds on the final robustness, float (2,)",
    "robustness_final": "the robustness is final (the formula's horizon is over), bool",
    "object_mass": "the episode's object mass (kg), float",
    "cost": "this step's cost: hard constraints broken at its sample (inside a keep-out ball, out of "
            "an until's corridor before its goal: coopenv.stl.ConstraintCost) plus 1 on the step a "
            "grasp tears; 0 at reset, float",
}
#: Keys of the ParallelEnv's infos with followers (n_followers > 0), from the wrenches the robots
#: computed for the last step (at reset, for the start state): :func:`coopenv.team.roles.follower_signals`;
#: zero after a physics failure.
TEAM_INFO_KEYS = {
    "load_share": "each follower's vertical force over m_o g / N_f, float (N_f,)",
    "internal_force_N": "the norm of the robots' internal forces stacked (N), float",
    "object_speed": "the object's speed, norm(pdot_o) (m/s), float",
    "object_spin": "its angular speed, norm(omega_o) (rad/s), float",
}
#: Keys of an env whose followers run the paper's law inside (every CoopManip-v* env; the
#: ParallelEnv with residual or damping follower actions, or followers as a baseline role).
ESTIMATE_INFO_KEYS = {
    "mass_estimates": "each follower's weight estimate m_hat (kg), float (N_f,)",
}


def termination_code(reason: str | None) -> int:
    """``info["termination"]`` for a termination reason (None: 0)."""
    if reason is None:
        return 0
    if reason not in TERMINATION_REASONS:
        raise ValueError(f"termination reason must be one of {TERMINATION_REASONS} or None, got {reason!r}")
    return 1 + TERMINATION_REASONS.index(reason)


def termination_reason(info: Mapping | int) -> str | None:
    """The failure that ended an episode, from its info (or its ``termination`` code): one of
    :data:`TERMINATION_REASONS`, or None while running or at a truncation."""
    code = info["termination"] if isinstance(info, Mapping) else info
    code = int(code)
    if not 0 <= code <= len(TERMINATION_REASONS):
        raise ValueError(f"termination: a code in 0..{len(TERMINATION_REASONS)}, got {code}")
    return None if code == 0 else TERMINATION_REASONS[code - 1]


def info_table() -> str:
    """The Markdown table of every key (docs/ecosystem.md shows it)."""
    rows = ["| key | when | meaning |", "|---|---|---|"]
    groups = (("always", INFO_KEYS), ("ParallelEnv, with followers", TEAM_INFO_KEYS),
              ("followers' law inside (every CoopManip id)", ESTIMATE_INFO_KEYS))
    for when, keys in groups:
        rows += [f"| `{k}` | {when} | {v} |" for k, v in keys.items()]
    return "\n".join(rows)
