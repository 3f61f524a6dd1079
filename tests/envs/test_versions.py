"""Env ids are versioned as Gymnasium does: every registered id has a version history, and its
defaults (the env config and the followers' gains it resolves to) are fingerprinted, so that a change
of them under the same id fails here until the id's suffix goes up."""

import dataclasses
import hashlib
import json
from pathlib import Path

import pytest

from coopenv.envs.config import EnvConfig
from coopenv.registration import VARIANTS, VERSION_HISTORY

FINGERPRINTS = Path(__file__).with_name("env_defaults.json")
#: fields added after the ids were registered whose default leaves every episode as it was, bit for
#: bit (each has a test saying so: tests/envs/test_perturbation.py for ``perturbation``,
#: tests/sim/test_objects.py for the object's fields); at their default they are not part of an id's
#: fingerprint, set to anything else they are
NEUTRAL_AT_DEFAULT = {name: getattr(EnvConfig(), name) for name in (
    "perturbation", "observation_dtype", "object_size", "object_com", "grasp_layout")}


def fingerprint(kwargs: dict) -> str:
    """A digest of everything an id's defaults set: its EnvConfig (nested configs included) and
    the followers' gains its ``follower_law`` resolves to."""
    config = EnvConfig(**kwargs)
    env = dataclasses.asdict(config)
    for name, default in NEUTRAL_AT_DEFAULT.items():
        if getattr(config, name) == default:
            del env[name]
    blob = json.dumps({"env": env, "followers": dataclasses.asdict(config.follower_config())},
                      sort_keys=True, default=repr)
    return hashlib.sha256(blob.encode()).hexdigest()


def test_every_id_has_a_dated_version_history():
    assert set(VERSION_HISTORY) == set(VARIANTS)
    for env_id, entries in VERSION_HISTORY.items():
        assert entries and all(e[:4] == "2026" and ": " in e for e in entries), env_id


@pytest.mark.parametrize("env_id", sorted(VARIANTS))
def test_an_ids_defaults_change_only_with_its_version(env_id):
    recorded = json.loads(FINGERPRINTS.read_text())
    assert env_id in recorded, f"{env_id}: a new id needs its fingerprint in {FINGERPRINTS.name}"
    assert fingerprint(VARIANTS[env_id]) == recorded[env_id], (
        f"the defaults of {env_id} changed: register the next version of the id (keep or refuse this one with a "
        f"pointer), add a line to coopenv.registration.VERSION_HISTORY and record the new id's fingerprint")


def test_the_fingerprint_sees_a_changed_default():
    assert fingerprint({}) != fingerprint({"follower_law": "projected"})
    assert fingerprint({}) != fingerprint({"failure_penalty": 2.0})
    assert fingerprint({}) != fingerprint({"perturbation": {"obs_noise": 0.001}})
