"""Gymnasium registrations, by string entry point: no environment module is imported until
``gymnasium.make`` builds one.

``import coopenv`` stays light (``coopenv.stl`` needs neither gymnasium nor pybullet), so it does not
import gymnasium itself: :func:`register_when_gymnasium_loads` registers the ids at once if
gymnasium is already imported, and otherwise right after gymnasium's own import finishes (an
import hook that removes itself). Either way ``import coopenv, gymnasium; gymnasium.make(...)``
finds them, in any order of the two imports.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys

__all__ = ["ENTRY_POINT", "VARIANTS", "MAX_EPISODE_STEPS", "FAMILY_ENV_IDS", "FORMULA_ENV_ID", "VERSION_HISTORY",
           "register_envs",
           "register_when_gymnasium_loads"]

ENTRY_POINT = "coopenv.envs.leader_env:CoopManipEnv"

#: id -> default keyword arguments
#: Short tasks need less force than the paper's 3 m funnels: 16 N / 2 N m keeps random exploration
#: from tearing the grasps (and is still a power of two).
_SHORT = {"leader_force_limit": 16.0, "leader_moment_limit": 2.0}
#: One height: the paper's followers as written (their benchmarks are defined on them).
_LEVEL = {**_SHORT, "follower_law": "paper"}
#: Beyond the paper's fragment: the same, and 12 rows of predicate features (every family fits).
_BEYOND = {**_LEVEL, "predicate_features": 12}
#: The followers of release 0.2 (FollowerConfig.band_v02): the ids registered before 0.3.0 keep them.
_BAND_V02: dict[str, object] = {"follower_law": "band_v02"}
VARIANTS: dict[str, dict[str, object]] = {
    "CoopManip-v1": {},  # the paper's task, dense reward, 20 Hz
    "CoopManip-v0": _BAND_V02,  # the same with the followers of release 0.2
    "CoopManipReach-v0": {"task": "reach", **_LEVEL},  # a random reach-and-hold, ~20 s episodes
    "CoopManipSequence-v0": {"task": "sequence", **_LEVEL},  # three waypoints with deadlines
    "CoopManipLift-v1": {"task": "lift", **_SHORT},  # a reach that also lifts or lowers 5-10 cm
    "CoopManipLift-v0": {"task": "lift", **_SHORT, **_BAND_V02},
    "CoopManipReachSparse-v0": {"task": "reach", "reward_mode": "sparse", **_LEVEL},
    # beyond the paper's fragment (coopenv.stl.planning): an obstacle, a choice, a corridor, a mixture
    # with the formula-generic task block (coopenv.stl.features) after LEADER_LAYOUT
    "CoopManipAvoid-v0": {"task": "avoid", **_BEYOND},
    "CoopManipEither-v0": {"task": "either", **_BEYOND},
    "CoopManipUntil-v0": {"task": "until", **_BEYOND},
    "CoopManipMix-v0": {"task": "mix", **_BEYOND},
    # nested and repeated goals, obstacles in a row, a gap no tube fits (coopenv.stl.rewrite, coverage)
    "CoopManipPatrol-v0": {"task": "patrol", **_BEYOND},
    "CoopManipSlalom-v0": {"task": "slalom", **_BEYOND},
    "CoopManipNarrow-v0": {"task": "narrow", **_BEYOND},
    "CoopManipDwell-v0": {"task": "dwell", **_BEYOND},
}

#: ``max_episode_steps`` of the ids whose horizon the task fixes: the paper's task, 350 s at the
#: default 20 Hz control rate (12 physics steps of 1/240 s). The families draw their horizon per
#: task seed (15-45 s), so their ids have none: the env truncates each episode at its own horizon
#: (``info["truncated_by_horizon"]``). An explicit ``control_substeps`` changes the steps of 350 s:
#: pass ``max_episode_steps=round(350 / control_dt)`` to ``gymnasium.make`` with it (the env cannot
#: see the TimeLimit gymnasium puts around it).
MAX_EPISODE_STEPS = {"CoopManip-v1": 7000, "CoopManip-v0": 7000}

#: the id a formula of the user's runs on (``gymnasium.make(FORMULA_ENV_ID, task="...")``)
FORMULA_ENV_ID = "CoopManip-v1"

#: task family -> the variant that runs it (its leader limits and follower law); a formula runs on FORMULA_ENV_ID
FAMILY_ENV_IDS = {"paper": "CoopManip-v1", "reach": "CoopManipReach-v0", "sequence": "CoopManipSequence-v0",
                  "lift": "CoopManipLift-v1", "avoid": "CoopManipAvoid-v0", "either": "CoopManipEither-v0",
                  "until": "CoopManipUntil-v0", "mix": "CoopManipMix-v0", "patrol": "CoopManipPatrol-v0",
                  "slalom": "CoopManipSlalom-v0", "narrow": "CoopManipNarrow-v0", "dwell": "CoopManipDwell-v0"}


_BAND = ("2026-12-16: the followers' default law became the settling band (FollowerConfig(); the estimate "
         "converges to m_o / N_f and the leader can lift), under the same id; follower_law='projected' gives the "
         "earlier followers")
_V1 = ("2026-12-19: the followers' band no longer ratchets or learns a push as weight (FollowerConfig: the "
       "settled estimate holds while the object is at rest, the learning window runs (13) as written and "
       "starts again on an estimate at or below zero); the same task, rewards and leader limits as v0")
_V0_KEPT = ("2026-12-19: kept with the followers it had, named follower_law='band_v02' "
            "(FollowerConfig.band_v02(), the same law bit for bit); v1 has the new followers")
_UNREAD = ("2026-12-19: FollowerConfig gained three fields of the band (settle_speed, centre_moves_at_rest, "
           "window_clamped); "
           "this id's paper law has no band and reads none of them, so its episodes are unchanged "
           "(tests/control/test_follower_band.py), and its fingerprint was recorded again")
#: each id's version history, oldest first: the date and what changed. From 0.2.0 on an id's suffix goes
#: up whenever its dynamics, rewards or defaults change (Gymnasium's rule), the old id kept or refused with
#: a pointer; tests/envs/test_versions.py fingerprints every id's defaults and fails when they change
#: under the same id. The two entries dated 2026-12-13 and 2026-12-16 predate that rule.
VERSION_HISTORY = {
    "CoopManip-v0": ["2026-12-12: first registered, the paper's follower law (13) as written",
                     "2026-12-13: the default law became (13) projected onto [0, 0.1] kg, under the same id", _BAND,
                     _V0_KEPT],
    "CoopManip-v1": [_V1],
    "CoopManipReach-v0": ["2026-12-12: first registered (the paper's follower law)", _UNREAD],
    "CoopManipSequence-v0": ["2026-12-12: first registered (the paper's follower law)", _UNREAD],
    "CoopManipReachSparse-v0": ["2026-12-12: first registered (the paper's follower law)", _UNREAD],
    "CoopManipLift-v0": ["2026-12-13: first registered, (13) projected onto [0, 0.1] kg", _BAND, _V0_KEPT],
    "CoopManipLift-v1": [_V1],
    "CoopManipAvoid-v0": ["2026-12-16: first registered (the paper's follower law)", _UNREAD],
    "CoopManipEither-v0": ["2026-12-16: first registered (the paper's follower law)", _UNREAD],
    "CoopManipUntil-v0": ["2026-12-16: first registered (the paper's follower law)", _UNREAD],
    "CoopManipMix-v0": ["2026-12-16: first registered (the paper's follower law)", _UNREAD],
    "CoopManipPatrol-v0": ["2026-12-22: first registered (the paper's follower law)"],
    "CoopManipSlalom-v0": ["2026-12-22: first registered (the paper's follower law)"],
    "CoopManipNarrow-v0": ["2026-12-22: first registered (the paper's follower law; no PPC plan by design)"],
    "CoopManipDwell-v0": ["2026-12-22: first registered (the paper's follower law)"],
}


def register_envs() -> None:
    """Register every id of :data:`VARIANTS` that gymnasium does not know yet."""
    import gymnasium

    for env_id, kwargs in VARIANTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs), disable_env_checker=False,
                               max_episode_steps=MAX_EPISODE_STEPS.get(env_id))


class _AfterGymnasiumImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself: wraps gymnasium's loader so that the ids are registered once its
    module has run."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_and_register(module):
            exec_module(module)
            register_envs()

        spec.loader.exec_module = exec_and_register
        return spec


def register_when_gymnasium_loads() -> None:
    if "gymnasium" in sys.modules:
        register_envs()
    elif not any(isinstance(f, _AfterGymnasiumImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasiumImport())
