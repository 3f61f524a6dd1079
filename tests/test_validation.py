"""One validation helper for every config's numbers: bool is refused everywhere, the error names
the field and the value."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from coopenv.actuation import ActuationConfig
from coopenv.control import FollowerConfig, LeaderConfig
from coopenv.envs import EnvConfig, RandomizationConfig
from coopenv.sim import SceneConfig, WorldConfig
from coopenv.team import TerminationConfig
from coopenv.teleop.leader import TeleopConfig
from coopenv.validation import check_int, check_non_negative, check_number, check_positive


@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10), st.booleans(), st.none(),
                 st.text(max_size=3)))
def test_checks_accept_exactly_the_finite_non_bool_numbers_in_range(v):
    number = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    for check, ok in ((check_positive, number and v > 0), (check_non_negative, number and v >= 0),
                      (lambda n, x: check_number(n, x, low=-1.0, high=1.0, high_open=True),
                       number and -1 <= v < 1)):
        if ok:
            assert check("field", v) == v
        else:
            with pytest.raises(ValueError, match="field"):
                check("field", v)
    if isinstance(v, int) and not isinstance(v, bool) and v >= 0:
        assert check_int("count", v, low=0) == v
    else:
        with pytest.raises(ValueError, match="count"):
            check_int("count", v, low=0)


def test_numpy_scalars_are_numbers():
    assert check_positive("x", np.float64(0.5)) == 0.5
    assert check_int("n", np.int64(3), low=1) == 3


@pytest.mark.parametrize("make, field", [
    (EnvConfig, "n_followers"), (EnvConfig, "control_substeps"), (EnvConfig, "object_mass"),
    (EnvConfig, "failure_penalty"), (SceneConfig, "n_leaders"), (SceneConfig, "grasp_radius"),
    (WorldConfig, "solver_iterations"), (WorldConfig, "time_step"), (ActuationConfig, "effort_scale"),
    (ActuationConfig, "arm_damping_compensation"), (FollowerConfig, "adaptation_gain"),
    (FollowerConfig, "band_fraction"), (LeaderConfig, "c2"), (LeaderConfig, "start_delay"),
    (TerminationConfig, "max_pitch"), (TerminationConfig, "fall_speed"), (RandomizationConfig, "yaw_noise"),
    (TeleopConfig, "max_force"),
])
def test_bool_is_refused_in_every_config(make, field):
    with pytest.raises(ValueError, match=field):
        make(**{field: True})
