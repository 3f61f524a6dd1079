"""The analytic kinematics against pybullet's own getLinkState / calculateJacobian /
calculateInverseDynamics, and the URDF reader's refusals."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.sim import ChainModel, Robot, World, urdf_path
from tests.reference import pybullet_kinematics


@pytest.fixture(scope="module")
def robot():
    w = World()
    yield Robot(w, urdf_path("youbot.urdf"))
    w.close()


def test_model_is_read_from_the_urdf(robot):
    m = robot.model
    assert m.joint_names == tuple(robot.joint_names)
    # the masses of every link on the chain: base 22 kg + arm links 0-5 + palm (the URDF's numbers)
    assert m.table[:, 6].sum() == pytest.approx(22.0 + 0.961 + 1.390 + 1.318 + 0.821 + 0.769 + 0.687 + 0.12)
    assert list(m.kinds[m.q_index >= 0]) == [2, 2, 1, 1, 1, 1, 1, 1]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=8, max_size=8), st.lists(st.floats(-2.0, 2.0), min_size=8, max_size=8))
def test_kinematics_match_pybullet(robot, q, qd):
    q, qd = np.array(q), np.array(qd)
    p, R, J, g = pybullet_kinematics(robot, q)
    robot.reset_joints(q, qd)
    st_ = robot.state
    np.testing.assert_allclose(st_.ee_pos, p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(st_.ee_rot, R, rtol=0, atol=1e-9)
    np.testing.assert_allclose(st_.jacobian, J, rtol=0, atol=1e-9)
    np.testing.assert_allclose(st_.gravity, g, rtol=0, atol=1e-9)
    np.testing.assert_allclose(st_.ee_twist, J @ qd, rtol=0, atol=1e-9)


def test_chain_reader_refuses_what_it_cannot_model(tmp_path):
    text = (urdf_path("youbot.urdf")).read_text()
    # a link with mass hanging off the chain (a second arm, say) is not a serial chain
    branch = text.replace(
        "</robot>",
        """
  <joint name="extra" type="revolute"><parent link="base_link"/><child link="extra_link"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="extra_link"><inertial><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
</robot>""",
    )
    path = tmp_path / "branch.urdf"
    path.write_text(branch)
    with pytest.raises(ValueError, match="extra"):
        ChainModel.from_urdf(path, "ee_link")
    with pytest.raises(ValueError, match="no_such_link"):
        ChainModel.from_urdf(urdf_path("youbot.urdf"), "no_such_link")
    with pytest.raises(ValueError, match="joint_order"):
        ChainModel.from_urdf(urdf_path("youbot.urdf"), "ee_link", ("base_x",))
