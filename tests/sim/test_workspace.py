"""The team's vertical workspace and the vertical force each arm can add."""

import numpy as np
import pytest

from coopenv.control import COMPILED_FUNNEL_LEADER
from coopenv.sim import SceneConfig
from coopenv.sim.workspace import team_workspace, vertical_workspace
from coopenv.stl import LIFT_HEIGHTS


@pytest.mark.parametrize("n_followers", [2, 3])
def test_workspace_holds_the_lift_family_with_room_to_spare(n_followers):
    ws = vertical_workspace(SceneConfig(n_followers=n_followers))
    assert ws.n_robots == n_followers + 1
    assert ws.start_height == pytest.approx(0.4)
    # the lift family's heights lie inside, with 2 cm for a funnel's overshoot at either end
    assert ws.z_min <= LIFT_HEIGHTS[0] - 0.02 and ws.z_max >= LIFT_HEIGHTS[1] + 0.02
    # and it is a real bound: the arms do stop somewhere within +-15 cm of the start
    assert ws.z_max < 0.55 and ws.z_min > 0.25
    assert "limit" in ws.limit_below and "cannot reach" in ws.limit_above
    assert np.all(np.diff(ws.heights) > 0)


def test_compiled_funnel_leader_asks_no_more_vertical_force_than_an_arm_can_add():
    ws = team_workspace(SceneConfig())
    lift, press = ws.lift_capacity.min(), ws.press_capacity.min()
    assert 0.5 < lift < 5.0 and press > lift  # the wrist: far below the bases' 60 N
    assert COMPILED_FUNNEL_LEADER.max_lift_force <= 0.8 * lift + 1e-6
    assert COMPILED_FUNNEL_LEADER.max_press_force <= 0.8 * press + 1e-6


def test_workspace_queries_and_their_errors():
    ws = team_workspace(SceneConfig())
    assert ws is team_workspace(SceneConfig(object_mass=0.2))  # the mass does not change the geometry
    assert ws.contains(0.4) and not ws.contains(0.7)
    assert ws.outside([0.3, 0.7, 0.1]) == [0.7, 0.1]
    lift, press = ws.capacity(0.45)
    assert lift > 0 and press > 0
    with pytest.raises(ValueError, match="outside the workspace"):
        ws.capacity(0.9)
    with pytest.raises(ValueError, match="step"):
        vertical_workspace(step=0.0)
    assert "heights" in ws.summary()
