"""One cooperative-manipulation episode: the scene, the actuation layer, observations, health.

:class:`CoopSimulation` is what the script ``baselines/ppc_leader.py`` and the environments step:
given one end-effector wrench per robot it applies the actuation layer, steps the physics and
reads the state back. It knows nothing of rewards or spaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..actuation import ActuationConfig, Actuator
from ..control.observation import FOLLOWER_LAYOUT
from ..sim import SceneConfig, WorldConfig, build_scene
from ..spatial import matrix_to_rpy

__all__ = ["SimulationConfig", "TerminationConfig", "CoopSimulation", "TERMINATION_REASONS"]

TERMINATION_REASONS = ("object_dropped", "grasp_broken", "orientation_singular", "physics_failed")


@dataclass(frozen=True)
class TerminationConfig:
    """When an episode has failed.

    Attributes:
        drop_height: the object counts as dropped when its height leaves z_o(0) +- this (default 0.1 m).
        grasp_tolerance: a grasp counts as broken when an end-effector is this far from its grasp
            point (default 0.02 m).
        max_pitch: the object's |pitch| at which J_or is taken as singular (default 1.3 rad; the
            singularity is at pi/2, Assumption 1).
    """

    drop_height: float = 0.1
    grasp_tolerance: float = 0.02
    max_pitch: float = 1.3

    def __post_init__(self):
        for name in ("drop_height", "grasp_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0):
                raise ValueError(f"{name} must be positive, got {v!r}")
        if not (0 < self.max_pitch < math.pi / 2):
            raise ValueError(f"max_pitch must be in (0, pi/2), got {self.max_pitch!r}")


@dataclass(frozen=True)
class SimulationConfig:
    """What an episode simulates and when it fails: scene, physics, actuation, termination."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    actuation: ActuationConfig = field(default_factory=ActuationConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)


class CoopSimulation:
    """The grasped scene with one actuator per robot; ``step(wrenches)`` advances one physics step."""

    def __init__(self, config: SimulationConfig | None = None):
        self.config = config if config is not None else SimulationConfig()
        self.scene = build_scene(self.config.scene, self.config.world)
        self.actuators = [Actuator(r, self.config.actuation) for r in self.scene.robots]
        self.z0 = float(self.scene.payload.state.p[2])
        self.steps = 0
        self._obs = [np.empty(FOLLOWER_LAYOUT.size) for _ in self.scene.robots]

    # ---------------------------------------------------------------------- properties
    @property
    def dt(self) -> float:
        return self.scene.world.time_step

    @property
    def time(self) -> float:
        return self.steps * self.dt

    @property
    def names(self) -> list[str]:
        return self.scene.names

    @property
    def n_followers(self) -> int:
        return self.scene.config.n_followers

    # ---------------------------------------------------------------------- stepping
    def step(self, wrenches) -> list[np.ndarray]:
        """Apply one wrench per robot (world frame, at the end-effector), step, read the state.

        Returns the joint torques that were commanded."""
        if len(wrenches) != len(self.actuators):
            raise ValueError(f"need {len(self.actuators)} wrenches, got {len(wrenches)}")
        taus = [a.apply(w) for a, w in zip(self.actuators, wrenches)]
        self.scene.world.step()
        self.steps += 1
        self.scene.update()
        return taus

    def observation(self, i: int) -> np.ndarray:
        """Agent i's measurements in :data:`FOLLOWER_LAYOUT` order (a fresh array)."""
        rs = self.scene.robots[i].state
        ps = self.scene.payload.state
        grasp = self.scene.grasps[i]
        obs = self._obs[i]
        obs[0] = self.time
        obs[1:4] = ps.p
        obs[4:7] = ps.eta
        obs[7:13] = ps.v
        obs[13:16] = rs.ee_pos
        obs[16:19] = matrix_to_rpy(rs.ee_rot)
        obs[19:25] = rs.ee_twist
        obs[25:28] = grasp.offset_position
        return obs.copy()

    def physics_ok(self) -> bool:
        """The cheap per-step check: the object's state is finite."""
        ps = self.scene.payload.state
        return bool(np.isfinite(ps.p).all() and np.isfinite(ps.v).all())

    def health(self) -> str | None:
        """None while the episode may go on, else one of :data:`TERMINATION_REASONS`."""
        ps = self.scene.payload.state
        if not (np.isfinite(ps.p).all() and np.isfinite(ps.v).all()):
            return "physics_failed"
        if not all(np.isfinite(r.state.q).all() for r in self.scene.robots):
            return "physics_failed"
        term = self.config.termination
        if abs(ps.p[2] - self.z0) > term.drop_height:
            return "object_dropped"
        if abs(ps.eta[1]) > term.max_pitch:
            return "orientation_singular"
        for g in self.scene.grasps:
            if g.position_error() > term.grasp_tolerance:
                return "grasp_broken"
        return None

    def close(self) -> None:
        self.scene.close()

