"""Perturbations of the team's world and of what it measures: the question "how far does a policy
hold?" asked of a controller (safe-control-gym's disturbances on inputs, observations and dynamics;
robosuite's corrupted and delayed observables).

:class:`PerturbationConfig` says what is perturbed and how strongly; every field is off by default,
and an episode with nothing on is the unperturbed one bit for bit (nothing here is even drawn).
:class:`EpisodePerturbation` is one episode's draw of it, from a generator spawned off the reset
seed's (so a seed fixes the perturbed episode, and the task, start and every other draw of the seed
stay those of the unperturbed episode):

* **forces from outside**: a force on the object's centre of mass and a moment on it, in a random
  direction, of a fixed magnitude, shaped in time (``step``: redrawn every period; ``impulse``: a
  short pulse at a random instant of every period; ``periodic``: a sinusoid along one direction);
* **a payload the followers do not know**: its mass drawn from a range, its centre of mass offset
  from the grasps' centre in the slab's plane (the weight's moment about the centre applied as an
  external moment, see :attr:`PerturbationConfig.com_offset`);
* **floor friction** on the bases' planar joints (Coulomb: the joints' motors hold a zero speed
  with at most the friction force, beside the torques the controllers command);
* **sensing**: Gaussian noise on every measured position and velocity and a delay of the whole
  measurement, in every observation row the agents and the controllers inside read
  (:meth:`coopenv.team.CoopSimulation.set_sensing`);
* **actuation**: the agents' actions applied some control steps late (:class:`ActionDelay`).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
import pybullet as pb

from ..control.observation import FOLLOWER_LAYOUT
from ..sim.objects import PAPER_OBJECT_SIZE
from ..validation import check_int, check_non_negative, check_number, is_number
from .capacity import check_payload

__all__ = ["PerturbationConfig", "EpisodePerturbation", "ActionDelay", "DISTURBANCE_SHAPES", "PERTURBATION_LEVELS"]

#: how the force and moment on the object change in time (:attr:`PerturbationConfig.slab_force_shape`)
DISTURBANCE_SHAPES = ("step", "impulse", "periodic")
#: the fields that set a perturbation's strength, each a number swept by ``coopenv sweep``; the
#: others shape them (``mass_range`` is swept by its upper end, the lower kept)
PERTURBATION_LEVELS = ("slab_force", "slab_torque", "obs_noise", "obs_noise_angle", "obs_delay", "action_delay",
                       "mass_range", "com_offset", "base_friction")
#: half the diagonal of the wheels' rectangle (m): the lever of the floor's friction on the base's yaw
#: (wheel centres at +-0.228, +-0.158 m from the base's origin)
WHEEL_LEVER = math.hypot(0.228, 0.158)
# the measured fields (FOLLOWER_LAYOUT) whose first three entries are a length or a linear speed;
# the rest of them (eta_o, omega_o, ee_eta, the end-effector's angular speed) are angles or angular speeds
_LINEAR_FIRST_THREE = ("p_o", "v_o", "ee_pos", "ee_twist")


@dataclass(frozen=True)
class PerturbationConfig:
    """What is perturbed in every episode, and how strongly (all off by default).

    Attributes:
        slab_force: magnitude (N) of the external force on the object's centre of mass (0: none).
        slab_torque: magnitude (N m) of the external moment on the object (0: none).
        slab_force_shape: ``step`` (default: piecewise constant, a new uniformly random direction
            every ``slab_force_period``), ``impulse`` (a pulse of ``impulse_duration`` at a uniformly
            random instant of every period, in a new random direction) or ``periodic``
            (magnitude x sin(2 pi t / period) along one random direction an episode); the moment
            has the same shape, its own directions.
        slab_force_direction: a fixed direction of the force (world frame, normalised here), or None
            (default: drawn as the shape says). (0, 0, 1) is a push up.
        slab_force_period: the shapes' period (s, default 2).
        impulse_duration: an impulse's length (s, default 0.1: two control steps).
        disturbance_start: seconds from the episode's start before the force and moment act
            (default 0: from the start, inside the followers' learning window, where a vertical
            part is learned as weight).
        obs_noise: standard deviation (m, m/s) of the Gaussian noise on every measured position
            and linear velocity (the object's, each end-effector's), drawn at every physics step.
        obs_noise_angle: standard deviation (rad, rad/s) of the noise on every measured angle and
            angular velocity (default 0).
        obs_delay: control steps by which every measurement is late (the clock is not).
        action_delay: control steps by which every agent's action is applied late (zeros before
            the first one arrives). Controllers run inside the env (its followers' law, a baseline
            PPC leader of the ParallelEnv) act at once on what they measure.
        mass_range: (low, high) kg of a uniform draw of the object's mass an episode, or None
            (the env's ``object_mass``). Within what the team can hold.
        com_offset: distance (m) of the object's centre of mass from its geometric centre (the
            grasps' centre) in the slab's plane, in a random direction an episode. It is the
            weight's moment about the centre, (R c) x m g, applied as an external moment on the
            object; the shift of the inertia about the centre, m |c|^2, is not modelled (under
            1 % of the slab's for offsets of a few centimetres). The followers' grasp offsets stay
            those from the geometric centre: nobody is told.
        base_friction: Coulomb friction coefficient between the bases' wheels and the floor: each
            base's planar joints resist motion with up to mu m g (N, x and y) and mu m g r (N m,
            yaw; r the wheels' lever, :data:`WHEEL_LEVER`), m the robot's mass (default 0).
        randomize_levels: draw every episode's levels (domain randomisation, default False): each
            magnitude above (force, moment, noises, offset, friction) uniformly between 0 and its
            value, each delay a whole number of steps from 0 to its value; ``mass_range`` is a
            range already.
    """

    slab_force: float = 0.0
    slab_torque: float = 0.0
    slab_force_shape: str = "step"
    slab_force_direction: tuple[float, float, float] | None = None
    slab_force_period: float = 2.0
    impulse_duration: float = 0.1
    disturbance_start: float = 0.0
    obs_noise: float = 0.0
    obs_noise_angle: float = 0.0
    obs_delay: int = 0
    action_delay: int = 0
    mass_range: tuple[float, float] | None = None
    com_offset: float = 0.0
    base_friction: float = 0.0
    randomize_levels: bool = False

    def __post_init__(self):
        if not isinstance(self.randomize_levels, (bool, np.bool_)):
            raise TypeError(f"perturbation.randomize_levels must be a bool, got {self.randomize_levels!r}")
        for name in ("slab_force", "slab_torque", "disturbance_start", "obs_noise", "obs_noise_angle",
                     "com_offset", "base_friction"):
            check_non_negative(f"perturbation.{name}", getattr(self, name))
        check_number("perturbation.slab_force_period", self.slab_force_period, low=0.0, low_open=True)
        check_number("perturbation.impulse_duration", self.impulse_duration, low=0.0, low_open=True)
        if self.slab_force_shape not in DISTURBANCE_SHAPES:
            raise ValueError(f"perturbation.slab_force_shape must be one of {DISTURBANCE_SHAPES}, "
                             f"got {self.slab_force_shape!r}")
        if self.slab_force_shape == "impulse" and self.impulse_duration > self.slab_force_period:
            raise ValueError(f"perturbation.impulse_duration {self.impulse_duration!r} is longer than "
                             f"perturbation.slab_force_period {self.slab_force_period!r}")
        for name in ("obs_delay", "action_delay"):
            check_int(f"perturbation.{name}", getattr(self, name), low=0)
        if self.slab_force_direction is not None:
            d = self.slab_force_direction
            v = np.asarray(d, dtype=float) if isinstance(d, (tuple, list)) and len(d) == 3 and all(map(is_number, d)) \
                else None
            if v is None or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0:
                raise ValueError(f"perturbation.slab_force_direction must be three finite numbers, not all 0, "
                                 f"got {d!r}")
            object.__setattr__(self, "slab_force_direction", tuple(float(x) for x in v / np.linalg.norm(v)))
        if self.com_offset >= 0.25:
            raise ValueError(f"perturbation.com_offset must be below 0.25 m (inside the slab), got {self.com_offset!r}")
        if self.mass_range is not None:
            pair = self.mass_range
            lo, hi = pair if isinstance(pair, (tuple, list)) and len(pair) == 2 else (None, None)
            if not (is_number(lo) and is_number(hi) and 0 < lo <= hi):
                raise ValueError(f"perturbation.mass_range must be (low, high) with 0 < low <= high, got {pair!r}")
            object.__setattr__(self, "mass_range", (float(lo), float(hi)))

    @property
    def active(self) -> bool:
        """Whether anything is perturbed (False: the unperturbed episode, nothing drawn)."""
        return self != PerturbationConfig()

    @property
    def disturbs(self) -> bool:
        """Whether a force or moment acts on the object from outside (the disturbance or the offset's)."""
        return self.slab_force > 0 or self.slab_torque > 0 or self.com_offset > 0

    def check_payload(self, n_followers: int, object_size=PAPER_OBJECT_SIZE) -> None:
        """ValueError naming ``perturbation.mass_range`` if its upper end is more than the team holds
        around ``object_size``."""
        if self.mass_range is not None and n_followers > 0:
            check_payload(self.mass_range[1], n_followers, "perturbation.mass_range", object_size)

    def summary(self) -> dict:
        """The fields that differ from the defaults (what a results file records)."""
        default = PerturbationConfig()
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) != getattr(default, f.name)}


def noise_std(config: PerturbationConfig) -> np.ndarray:
    """The noise's standard deviation of each measured entry (p_o .. ee_twist of FOLLOWER_LAYOUT)."""
    start = FOLLOWER_LAYOUT.slice("p_o").start
    std = np.full(FOLLOWER_LAYOUT.slice("grasp_offset").start - start, float(config.obs_noise_angle))
    for name in _LINEAR_FIRST_THREE:
        first = FOLLOWER_LAYOUT.slice(name).start - start
        std[first:first + 3] = config.obs_noise
    return std


#: the magnitudes ``randomize_levels`` draws between 0 and their value, and the delays it draws in steps
_MAGNITUDES = ("slab_force", "slab_torque", "obs_noise", "obs_noise_angle", "com_offset", "base_friction")
_DELAYS = ("obs_delay", "action_delay")


def draw_levels(config: PerturbationConfig, rng: np.random.Generator) -> PerturbationConfig:
    """One episode's levels under ``randomize_levels`` (the draws in a fixed order)."""
    drawn: dict[str, Any] = {name: float(rng.uniform(0.0, getattr(config, name))) for name in _MAGNITUDES}
    drawn.update({name: int(rng.integers(0, getattr(config, name) + 1)) for name in _DELAYS})
    return replace(config, randomize_levels=False, **drawn)


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


class _Shape:
    """One disturbance's value in time (a vector of fixed magnitude, :data:`DISTURBANCE_SHAPES`),
    its random directions and instants drawn from its own generator, period by period as time reaches them."""

    def __init__(self, magnitude: float, config: PerturbationConfig, rng: np.random.Generator,
                 direction: tuple | None = None):
        self.magnitude, self.shape = float(magnitude), config.slab_force_shape
        self._direction = None if direction is None else np.asarray(direction, dtype=float)
        self.period, self.pulse = config.slab_force_period, config.impulse_duration
        self.start = config.disturbance_start
        self._rng = rng
        self._periods: list[tuple[np.ndarray, float]] = []  # (direction, impulse onset) of each period

    def _period(self, k: int) -> tuple[np.ndarray, float]:
        while len(self._periods) <= k:
            direction = _unit(self._rng) if self._direction is None else self._direction
            onset = float(self._rng.uniform(0.0, self.period - self.pulse))
            self._periods.append((direction, onset))
        return self._periods[k]

    def value(self, t: float) -> np.ndarray:
        """The vector at time ``t`` (s from the episode's start)."""
        s = t - self.start
        if self.magnitude == 0.0 or s < 0.0:
            return np.zeros(3)
        if self.shape == "periodic":
            return self.magnitude * math.sin(2.0 * math.pi * s / self.period) * self._period(0)[0]
        k = int(s // self.period)
        direction, onset = self._period(k)
        if self.shape == "impulse" and not onset <= s - k * self.period < onset + self.pulse:
            return np.zeros(3)
        return self.magnitude * direction


class EpisodePerturbation:
    """One episode's draw of a :class:`PerturbationConfig` (see the module): built before the
    simulation (``mass``), applied to it by :meth:`attach`, then :meth:`before_step` at every physics step.

    Args:
        config: what is perturbed.
        rng: the episode's own generator (spawned off the reset seed's, so that the seed's other
            draws stay as they were); the draws happen in a fixed order.
        object_mass: the mass used when ``mass_range`` is None.
    """

    def __init__(self, config: PerturbationConfig, rng: np.random.Generator, object_mass: float):
        if config.randomize_levels:
            config = draw_levels(config, rng)
        #: the episode's levels (the config's, or drawn from them under ``randomize_levels``)
        self.config = config
        self.mass = float(rng.uniform(*config.mass_range)) if config.mass_range is not None else float(object_mass)
        angle = float(rng.uniform(0.0, 2.0 * math.pi))
        #: the centre of mass's offset from the geometric centre, object frame (m)
        self.com_offset = config.com_offset * np.array([math.cos(angle), math.sin(angle), 0.0])
        force_rng, torque_rng, self._noise_rng = rng.spawn(3)
        self.force = _Shape(config.slab_force, config, force_rng, config.slab_force_direction)
        self.torque = _Shape(config.slab_torque, config, torque_rng)
        self._sim: Any = None  # the CoopSimulation of attach()

    def attach(self, sim, control_substeps: int) -> None:
        """Apply the episode's friction and sensing to ``sim`` (a :class:`~coopenv.team.CoopSimulation`
        on the episode's new or rearranged scene)."""
        from .limits import robot_masses

        config, cid = self.config, sim.scene.world.client_id
        gravity = abs(float(sim.config.world.gravity))
        mass, _ = robot_masses(sim.config.scene.robot_urdf)
        force = config.base_friction * mass * gravity
        for robot in sim.scene.robots:
            pb.setJointMotorControlArray(robot.body_id, robot.joint_indices[:robot.n_base], pb.VELOCITY_CONTROL,
                                         targetVelocities=[0.0] * robot.n_base,
                                         forces=[force, force, force * WHEEL_LEVER][:robot.n_base],
                                         physicsClientId=cid)
        sim.set_sensing(noise_std(config), config.obs_delay * control_substeps, self._noise_rng)
        self._sim = sim
        self._weight = self.mass * gravity

    def wrench(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The external force (N) and moment (N m) on the object at time ``t``, world frame: the
        disturbance's and the centre of mass offset's."""
        force, torque = self.force.value(t), self.torque.value(t)
        if self.config.com_offset > 0:
            r = self._sim.scene.payload.state.R @ self.com_offset
            torque = torque + np.cross(r, (0.0, 0.0, -self._weight))
        return force, torque

    def before_step(self, _k: int) -> None:
        """Apply the external wrench for the physics step about to be taken (pybullet clears
        external forces after each step). A rollout's ``before_step``."""
        if not self.config.disturbs:
            return
        sim = self._sim
        force, torque = self.wrench(sim.time)
        payload, cid = sim.scene.payload, sim.scene.world.client_id
        pb.applyExternalForce(payload.body_id, -1, force.tolist(), payload.state.p.tolist(), pb.WORLD_FRAME,
                              physicsClientId=cid)
        pb.applyExternalTorque(payload.body_id, -1, torque.tolist(), pb.WORLD_FRAME, physicsClientId=cid)


class ActionDelay:
    """A delay line of ``steps`` control steps: :meth:`__call__` takes this step's action and returns
    the one given ``steps`` calls ago (``zero`` until then); ``steps=0`` returns its input."""

    def __init__(self, steps: int, zero):
        check_int("action_delay", steps, low=0)
        self._queue: deque = deque([zero] * steps)

    def __call__(self, action):
        if not self._queue:
            return action
        self._queue.append(action)
        return self._queue.popleft()
