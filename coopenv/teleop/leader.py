"""A person as the leader: the device's commanded motion turned into the leader's wrench.

The paper's framework leaves the leader free ("any entity that possesses knowledge of the tasks",
end of Section V): here it is a velocity loop on the object. The device commands a twist (as
fractions of the speed limits); the command is rate-limited (a key press ramps the motion up and
a release ramps it down), and the object wrench

    f = K_v (v_cmd - v_o) + K_i int (v_cmd - v_o) dt,     m = K_w (w_cmd - omega_o) - K_eta [roll, pitch, 0]^T

(roll and pitch held level, yaw turned at the commanded rate; the integral makes the object cover
the distance commanded although the bases' damping and the followers' springs resist, and is
clamped so that it alone never asks for more than the force limit) is clipped to the leader's force and
moment limits and mapped to the grasp with u_l = J_ol^-T w (eq. (6)), as the PPC leader does. A
person therefore commands motion, never raw force, and no key sequence asks for more than the
limits the PPC leader has. Observation in, wrench out, like every policy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..control.observation import FOLLOWER_LAYOUT, check_agent_observation
from ..spatial import agent_wrench_into
from ..validation import check_positive
from .devices import Device

__all__ = ["TeleopConfig", "TeleopLeader"]

_T, _P, _V, _OFF = (FOLLOWER_LAYOUT.slice(n).start for n in ("t", "p_o", "v_o", "grasp_offset"))


@dataclass(frozen=True)
class TeleopConfig:
    """Limits and gains of the teleoperated leader.

    Attributes:
        max_speed: object speed per axis at full command, m/s (default 0.2).
        max_yaw_rate: yaw rate at full command, rad/s (default 0.3).
        max_acceleration: the command's ramp, m/s^2 (and rad/s^2 for yaw; default 0.25).
        velocity_gain: K_v, N per m/s of velocity error (default 60).
        integral_gain: K_i, N per m of accumulated velocity error (default 20).
        yaw_rate_gain: K_w on the yaw rate error, N m s/rad (default 1.0).
        level_gain: K_eta holding roll and pitch at zero, N m/rad (default 0.5), with damping
            ``level_damping`` N m s/rad (default 0.1).
        max_force, max_moment: the wrench's clip (default 16 N, 2 N m: the short-task variants'
            leader limits).
    """

    max_speed: float = 0.2
    max_yaw_rate: float = 0.3
    max_acceleration: float = 0.25
    velocity_gain: float = 60.0
    integral_gain: float = 20.0
    yaw_rate_gain: float = 1.0
    level_gain: float = 0.5
    level_damping: float = 0.1
    max_force: float = 16.0
    max_moment: float = 2.0

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            check_positive(name, getattr(self, name))


@dataclass
class TeleopLeader:
    """The leader a device drives (see the module docstring)."""

    device: Device
    config: TeleopConfig = field(default_factory=TeleopConfig)

    def __post_init__(self):
        if not isinstance(self.device, Device):
            raise TypeError(f"device must be a coopenv.teleop.Device, got {type(self.device).__name__}")
        c = self.config
        self._scale = np.array([c.max_speed] * 3 + [0.0, 0.0, c.max_yaw_rate])
        self.reset()

    def reset(self) -> None:
        self.command = np.zeros(6)  # the ramped twist command
        self.integral = np.zeros(3)  # int (v_cmd - v_o) dt, m
        self._t_prev: float | None = None
        self.last_state = None

    def act(self, obs) -> np.ndarray:
        o = check_agent_observation(obs, "TeleopLeader", None)
        t = float(o[_T])
        state = self.device.state(t)
        self.last_state = state
        target = np.clip(np.asarray(state.velocity, dtype=float), -1.0, 1.0) * self._scale
        dt = 0.0 if self._t_prev is None or t < self._t_prev else t - self._t_prev
        self._t_prev = t
        step = self.config.max_acceleration * dt
        self.command += np.clip(target - self.command, -step, step)
        c = self.config
        v, eta = o[_V : _V + 6], o[_P + 3 : _P + 6]
        w = np.empty(6)
        error = self.command[:3] - v[:3]
        bound = c.max_force / c.integral_gain
        self.integral = np.clip(self.integral + error * dt, -bound, bound)
        w[:3] = np.clip(c.velocity_gain * error + c.integral_gain * self.integral, -c.max_force, c.max_force)
        w[3] = -c.level_gain * eta[0] - c.level_damping * v[3]
        w[4] = -c.level_gain * eta[1] - c.level_damping * v[4]
        w[5] = c.yaw_rate_gain * (self.command[5] - v[5])
        w[3:] = np.clip(w[3:], -c.max_moment, c.max_moment)
        out = np.empty(6)
        agent_wrench_into(eta, o[_OFF : _OFF + 3], w, out)
        return out
