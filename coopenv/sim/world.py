"""A pybullet world that owns its own physics client.

Every pybullet call in coopenv passes this world's ``client_id`` explicitly, so several worlds
(several environments) live side by side in one process without sharing state.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import pybullet as pb
import pybullet_data

from ..validation import check_int, check_non_negative, check_number

__all__ = ["WorldConfig", "World", "DisplayUnavailableError", "display_problem", "PHYSICS_RATES", "SOLVER_ITERATIONS",
           "COLLISION_GROUP_ROBOT",
           "COLLISION_GROUP_OBJECT", "COLLISION_GROUP_FLOOR"]

#: The physics rates (Hz) the environments and scripts offer, each with its fidelity measured
#: (docs/speed.md, ``python docs/fast_physics.py``): 240, pybullet's default and the paper's runs,
#: and 120, the opt-in fast mode (half the physics steps per simulated second).
PHYSICS_RATES = (240, 120)
#: The constraint-solver iterations each rate runs with (:meth:`WorldConfig.for_rate`). At 120 Hz the
#: grasps are softer: with 50 iterations PPC tore a grasp at the leader's start on one of 100
#: held-out reach tasks and dropped the slab on one of 100 sequence tasks; with 60 none of the 200
#: (largest grasp error 17.4 mm against the 20 mm tolerance; 75: 12.5 mm, but the fast mode's
#: speed-up falls to 1.77; ``python docs/fast_physics_failures.py``, docs/speed.md).
SOLVER_ITERATIONS = {240: 50, 120: 60}

#: Collision groups: robots touch other robots, the object touches the floor only. The grasping
#: links would otherwise push the rigidly held slab off its grasp (and cost a contact solve a step).
COLLISION_GROUP_ROBOT = 1
COLLISION_GROUP_OBJECT = 2
COLLISION_GROUP_FLOOR = 4


@dataclass(frozen=True)
class WorldConfig:
    """Physics settings of a :class:`World`.

    Attributes:
        time_step: physics step in seconds (default 1/240 s, pybullet's own default).
        gravity: magnitude of gravity along -z in m/s^2 (default 9.81).
        solver_iterations: constraint solver iterations per step (default None: the rate's, from
            :data:`SOLVER_ITERATIONS`, 50 for any other time step; the closed chain of three arms
            through one light slab needs them to hold the grasps stiff).
        gui: open pybullet's GUI instead of the headless DIRECT mode (default False).
        floor: load a floor plane (default True).
    """

    time_step: float = 1.0 / 240.0
    gravity: float = 9.81
    solver_iterations: int | None = None
    gui: bool = False
    floor: bool = True

    def __post_init__(self) -> None:
        check_number("time_step", self.time_step, low=0.0, high=0.05, low_open=True)
        check_non_negative("gravity", self.gravity)
        if self.solver_iterations is not None:
            check_int("solver_iterations", self.solver_iterations, low=1)

    @property
    def iterations(self) -> int:
        """The solver iterations the world runs: ``solver_iterations``, or the rate's."""
        if self.solver_iterations is not None:
            return int(self.solver_iterations)
        for hz, n in SOLVER_ITERATIONS.items():
            if abs(self.time_step * hz - 1.0) < 1e-9:
                return n
        return SOLVER_ITERATIONS[240]

    @classmethod
    def for_rate(cls, physics_hz: int, **kwargs) -> WorldConfig:
        """The settings of a rate of :data:`PHYSICS_RATES` (its time step; the solver iterations
        follow it, :data:`SOLVER_ITERATIONS`), other fields from ``kwargs``."""
        if physics_hz not in PHYSICS_RATES:
            raise ValueError(f"physics_hz must be one of {PHYSICS_RATES}, got {physics_hz!r}")
        return cls(time_step=1.0 / physics_hz, **kwargs)


class DisplayUnavailableError(RuntimeError):
    """pybullet's GUI was asked for where it cannot open a window. Raised before connecting: on
    Linux, pybullet's GUI connect ends the whole process (``exit()``) when no X server answers."""


def display_problem(environ=None, platform: str | None = None) -> str | None:
    """Why pybullet's GUI cannot open a window here (None: it can, as far as can be told without
    connecting). On Linux the GUI needs an X display: ``DISPLAY`` set and, for a local display
    (``:N``), its socket present. Other platforms are not checked."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if not platform.startswith("linux"):
        return None
    display = environ.get("DISPLAY", "")
    if not display:
        return ("DISPLAY is not set: there is no X display for pybullet's GUI (run under a virtual display, "
                "e.g. `xvfb-run -a python ...`, or use render_mode='rgb_array')")
    host, _, number = display.partition(":")
    number = number.split(".")[0]
    if host in ("", "unix") and number.isdigit() and not os.path.exists(f"/tmp/.X11-unix/X{number}"):
        return (f"DISPLAY={display!r} names a local X display whose socket /tmp/.X11-unix/X{number} does not "
                "exist: no X server answers there (start one, e.g. `xvfb-run -a python ...`, or use "
                "render_mode='rgb_array')")
    return None


class World:
    """One physics client: create, step, close. Usable as a context manager."""

    def __init__(self, config: WorldConfig | None = None):
        self.config = config if config is not None else WorldConfig()
        if self.config.gui:
            problem = display_problem()
            if problem is not None:
                raise DisplayUnavailableError(f"world.gui: {problem}")
        mode = pb.GUI if self.config.gui else pb.DIRECT
        self.client_id: int = pb.connect(mode)
        if self.client_id < 0:
            raise RuntimeError("pybullet could not open a physics client")
        cid = self.client_id
        self._drawing_paused = False
        pb.resetSimulation(physicsClientId=cid)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.config.time_step,
            numSolverIterations=self.config.iterations,
            numSubSteps=0,
            physicsClientId=cid,
        )
        pb.setGravity(0.0, 0.0, -self.config.gravity, physicsClientId=cid)
        if self.config.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=cid)
        self.floor_id: int | None = None
        if self.config.floor:
            with self.drawing_paused():
                self.floor_id = pb.loadURDF(pybullet_data.getDataPath() + "/plane.urdf", physicsClientId=cid)
            pb.setCollisionFilterGroupMask(
                self.floor_id, -1, COLLISION_GROUP_FLOOR, COLLISION_GROUP_OBJECT, physicsClientId=cid
            )
        self.step_count = 0

    @property
    def time_step(self) -> float:
        return self.config.time_step

    @property
    def time(self) -> float:
        """Simulated time in seconds since the world was made."""
        return self.step_count * self.config.time_step

    @property
    def connected(self) -> bool:
        return self.client_id >= 0 and pb.isConnected(physicsClientId=self.client_id)

    @contextmanager
    def drawing_paused(self) -> Iterator[None]:
        """A GUI window draws nothing inside this block; outside a GUI, a no-op. Bodies load
        while drawing is paused: each load in a drawing window waits on the renderer (under a
        virtual display five URDF robots took 8.7 s to load, 0.19 s paused). Nested blocks draw
        again only when the outermost one ends."""
        if not self.config.gui or self._drawing_paused:
            yield
            return
        self._drawing_paused = True
        pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 0, physicsClientId=self.client_id)
        try:
            yield
        finally:
            self._drawing_paused = False
            if self.connected:
                pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 1, physicsClientId=self.client_id)

    def step(self) -> None:
        """Advance the physics by one time step."""
        pb.stepSimulation(physicsClientId=self.client_id)
        self.step_count += 1

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.client_id >= 0:
            if pb.isConnected(physicsClientId=self.client_id):
                pb.disconnect(physicsClientId=self.client_id)
            self.client_id = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - interpreter shutdown order varies
        try:
            self.close()
        except Exception:
            pass
