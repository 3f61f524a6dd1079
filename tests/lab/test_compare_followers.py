"""train/compare_followers.py: the change between two follower policies, in newtons."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.lab.compare_followers import compare, damping, parse_args, wrench_scale


def test_wrench_scale_reads_the_env_config_limits():
    assert wrench_scale({}).tolist() == [16.0, 16.0, 16.0, 2.0, 2.0, 2.0]
    assert wrench_scale({"follower_force_limit": 8.0, "follower_moment_limit": 1.0}).tolist() == [8, 8, 8, 1, 1, 1]


@settings(max_examples=30, deadline=None)
@given(d=st.floats(0.1, 10.0), offset=st.floats(-1.0, 1.0))
def test_damping_recovers_a_dampers_constant(d, offset):
    rng = np.random.default_rng(0)
    v = rng.normal(0.0, 0.05, (200, 3))
    force = np.c_[-d * v[:, 0] + offset, -d * v[:, 1] - offset]
    assert damping(force, v) == pytest.approx([d, d], rel=1e-9)


def test_compare_reports_the_bias_at_rest_and_the_release_speed_it_implies():
    rng = np.random.default_rng(1)
    v = rng.normal(0.0, 0.05, (500, 3))
    v[:100] *= 0.01  # a fifth of the samples at rest (under 5 mm/s)
    scale = wrench_scale({})
    reference = np.zeros((500, 6))
    reference[:, 0] = -1.4 * v[:, 0] / 16.0  # 1.4 N s/m along x and y, in action units
    reference[:, 1] = -1.4 * v[:, 1] / 16.0
    reference[:, 2] = 0.015
    same = compare(reference, reference.copy(), v, scale)
    assert same["rms_change"] == [0.0] * 6 and same["implied_release_speed_m_s"] == 0.0
    assert same["rest_samples"] == 100
    moved = reference.copy()
    moved[:, 0] += 0.14 / 16.0  # a constant 0.14 N push along x
    row = compare(reference, moved, v, scale)
    assert row["mean_change"][0] == pytest.approx(0.14) and row["rest_change"][0] == pytest.approx(0.14)
    assert row["rms_change"][0] == pytest.approx(0.14)
    assert row["reference_damping_Ns_per_m"] == pytest.approx([1.4, 1.4])
    assert row["damping_Ns_per_m"] == pytest.approx([1.4, 1.4])
    assert row["implied_release_speed_m_s"] == pytest.approx(0.1)  # 0.14 N against 1.4 N s/m
    pushing = reference.copy()
    pushing[:, 0] = 0.5 * v[:, 0] / 16.0 + 0.01  # a push that grows with the speed: no rest
    assert compare(reference, pushing, v, scale)["implied_release_speed_m_s"] == float("inf")
    moving = np.full_like(v, 0.1)
    with pytest.raises(ValueError, match="rest_speed"):
        compare(reference, moved, moving, scale)


def test_held_out_seeds_and_a_release_without_time_are_refused(capsys):
    with pytest.raises(SystemExit):
        parse_args(["--clone", "x", "--checkpoints", "y", "--seeds", "9000", "10000"])
    assert "[10000] are not training seeds" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_args(["--clone", "x", "--checkpoints", "y", "--release-seconds", "0"])
    assert "--release-seconds must be > 0, got 0.0" in capsys.readouterr().err
