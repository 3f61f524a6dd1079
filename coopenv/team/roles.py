"""What a follower is for, measured on the team's state: the quantities behind the followers'
role reward and the multi-agent metrics.

The paper's followers (Section III, the law (12)-(14) and Theorem 1) promise three things, and
each has a number here:

* **carry the weight**: the load share of follower i, its commanded vertical force over its share
  of the weight, ``u_i,z / (m_o g / N_f)``. The estimate m_hat_i converges to m_o / N_f, so the
  paper's followers hold ~1 each and the leader's wrench goes to the motion alone;
* **comply, do not fight**: the internal wrench, the part of the agents' wrenches that cancels in
  the object's net wrench (:func:`coopenv.spatial.internal_wrenches`: u - G^+ G u). Agents that
  push against each other squeeze the object without moving it; the paper's followers are a
  spring and a damper about the object's motion, and squeeze it little;
* **bring it to rest**: the object's speed while the leader is idle (Theorem 1: with the leader's
  wrench gone, the followers drive the object's velocity to zero).

The mass is privileged knowledge: it enters these numbers (a reward, a metric), never a
follower's observation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spatial import internal_wrenches
from ..validation import check_positive

__all__ = ["FollowerSignals", "follower_signals"]


@dataclass(frozen=True)
class FollowerSignals:
    """The three quantities at one instant (see the module).

    Attributes:
        load_share: (N_f,) each follower's vertical force over m_o g / N_f.
        internal_force: (N,) the norm of the force part of each robot's internal wrench (N).
        internal_force_total: the norm of all robots' internal forces stacked (N).
        object_speed: |pdot_o| (m/s).
        object_spin: |omega_o|, the object's angular speed (rad/s).
    """

    load_share: np.ndarray
    internal_force: np.ndarray
    internal_force_total: float
    object_speed: float
    object_spin: float


def follower_signals(sim, mass: float) -> FollowerSignals:
    """The quantities of a :class:`~coopenv.team.CoopSimulation` after its last step (the wrenches
    the robots computed for it), for an object of ``mass`` kg."""
    check_positive("mass", mass)
    nf = sim.n_followers
    wrenches = sim.wrenches
    share = mass * float(sim.config.world.gravity) / nf if nf else 1.0
    internal = internal_wrenches(sim.grasp_offsets, wrenches)[:, :3]
    per_robot = np.linalg.norm(internal, axis=1)
    return FollowerSignals(
        load_share=wrenches[:nf, 2] / share,
        internal_force=per_robot,
        internal_force_total=float(np.sqrt(np.sum(per_robot ** 2))),
        object_speed=float(np.linalg.norm(sim.scene.payload.state.v[:3])),
        object_spin=float(np.linalg.norm(sim.scene.payload.state.v[3:])),
    )
