"""The follower's adaptive stiffness controller (the seed's Section V.A-V.B, eq. (12)-(14))."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import math

from ..spatial import agent_wrench, rotate_rpy
from .observation import FOLLOWER_LAYOUT, ObservationLayout

__all__ = ["FollowerConfig", "AdaptiveStiffnessFollower"]


def _diag6(values, name):
    v = np.asarray(values, dtype=float)
    if v.shape == ():
        v = np.full(6, float(v))
    if v.shape != (6,) or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError(f"{name} must be a non-negative scalar or 6 values, got {values!r}")
    return v


@dataclass(frozen=True)
class FollowerConfig:
    """Gains of the adaptive stiffness follower.

    Attributes:
        stiffness: K_x, diagonal, on Delta x_e = x_od - x_o in [p, eta] coordinates (N/m, N m/rad;
            default 1, the authors' value).
        damping: K_v, diagonal, on the object twist v_o (default 1 N s/m on the linear part, as
            the authors; 0.1 N m s/rad on the angular part: with followers alone the roll about
            their grasp line is carried by their light wrists, and at 240 Hz a damping with
            K_v dt / I above ~2 (I ~ 1.5e-3 kg m^2 for the default slab) oscillates).
        adaptation_gain: Gamma on the weight parameter gamma_o = m_o (default 10). Integrating
            (13) gives m_hat(t) = m_hat(0) - Gamma g (z_o(t) - z_o(0)): the followers act as a
            vertical spring of stiffness N_f Gamma g^2 and share the weight with whatever else
            holds the object's height (the leader's PPC). Gamma = 10 makes that spring about 15x
            stiffer than the default leader's, so the estimates settle within a few percent of
            m_o / N_f; the authors' 0.1 would let a 0.5 kg slab sag 25 cm.
        set_point_time_constant: tau of the set point's moving average (default 0.5 s, authors').
        initial_estimate: m_hat(0) in kg (default 0: the weight is unknown).
        gravity: g in m/s^2 for the regressor Y_o = [0, 0, g, 0, 0, 0]^T (default 9.81).
    """

    stiffness: float | tuple = 1.0
    damping: float | tuple = (1.0, 1.0, 1.0, 0.1, 0.1, 0.1)
    adaptation_gain: float = 10.0
    set_point_time_constant: float = 0.5
    initial_estimate: float = 0.0
    gravity: float = 9.81

    def __post_init__(self):
        _diag6(self.stiffness, "stiffness")
        _diag6(self.damping, "damping")
        for name in ("adaptation_gain", "set_point_time_constant", "gravity"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if not (isinstance(self.initial_estimate, (int, float)) and np.isfinite(self.initial_estimate)):
            raise ValueError(f"initial_estimate must be a finite number, got {self.initial_estimate!r}")


@dataclass
class AdaptiveStiffnessFollower:
    """u_fi = J_oi^-T (Y_o gamma_hat + J_or^-T K_x Delta x_e - K_v v_o).

    * Weight estimate, eq. (12)-(13): g_o = Y_o gamma_o with gamma_o = m_o and
      Y_o = [0, 0, g, 0, 0, 0]^T; gamma_hat_dot = -Gamma Y_o^T v_o, so the estimate grows while the
      object sinks. Each follower applies the whole compensation term, so with N_f followers each
      estimate settles near m_o / N_f (the paper's Fig. 4).
    * Set point: the exponential moving average tau xdot_od + x_od = x_o (integrated exactly over
      each step), and Delta x_e = x_od - x_o (angles wrapped). The object therefore comes to rest
      where the leader last released it (Theorem 1), not back at its start.
    * Wrench, eq. (14) per agent: the paper writes J_oi^-1 and J_or^-1; the wrench mapping and its
      own Lyapunov proof (V_dot = v_o^T G_f^T u_f ...) need the inverse transposes, which is what
      is applied here. The robot's own gravity g_fi is added by the actuation layer.

    Observation in (:data:`FOLLOWER_LAYOUT` or a layout that contains its fields), wrench out.
    """

    config: FollowerConfig = field(default_factory=FollowerConfig)
    layout: ObservationLayout = FOLLOWER_LAYOUT

    def __post_init__(self):
        self.K_x = _diag6(self.config.stiffness, "stiffness")
        self.K_v = _diag6(self.config.damping, "damping")
        self._K_x, self._K_v = self.K_x.tolist(), self.K_v.tolist()
        self.reset()

    def reset(self) -> None:
        self.m_hat = float(self.config.initial_estimate)
        self._x_od: list[float] | None = None  # the set point x_od, from the first observation on
        self._t_prev: float | None = None

    def act(self, obs) -> np.ndarray:
        L = self.layout
        o = L.check(obs, "AdaptiveStiffnessFollower").tolist()  # scalar math: see the leader
        t = o[L.slice("t").start]
        i_p, i_v, i_g = (L.slice(n).start for n in ("p_o", "v_o", "grasp_offset"))
        x_o, v, offset = o[i_p : i_p + 6], o[i_v : i_v + 6], o[i_g : i_g + 3]
        cfg = self.config
        if self._x_od is None or self._t_prev is None or t < self._t_prev:
            self._x_od = list(x_o)
            dt = 0.0
        else:
            dt = t - self._t_prev
        self._t_prev = t
        # (13): gamma_hat_dot = -Gamma Y_o^T v_o
        self.m_hat -= cfg.adaptation_gain * cfg.gravity * v[2] * dt
        # set point: tau xdot_od + x_od = x_o, exact over the step (angles wrapped)
        alpha = 1.0 - math.exp(-dt / cfg.set_point_time_constant)
        x_od = self._x_od
        dx = [0.0] * 6
        for i in range(6):
            d = x_o[i] - x_od[i]
            if i >= 3:
                d = (d + math.pi) % (2 * math.pi) - math.pi
                x_od[i] = (x_od[i] + alpha * d + math.pi) % (2 * math.pi) - math.pi
                dx[i] = (x_od[i] - x_o[i] + math.pi) % (2 * math.pi) - math.pi
            else:
                x_od[i] += alpha * d
                dx[i] = x_od[i] - x_o[i]
        # object wrench: Y_o gamma_hat + J_or^-T K_x dx - K_v v_o
        K_x, K_v = self._K_x, self._K_v
        k = [K_x[i] * dx[i] for i in range(6)]
        pitch, yaw = x_o[4], x_o[5]
        cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
        if abs(cp) < 1e-9:
            raise ValueError(f"object pitch {pitch!r} is at the roll-pitch-yaw singularity (Assumption 1)")
        # T(eta)^-T applied to the angular stiffness term
        m0 = (cy / cp) * k[3] - sy * k[4] + (cy * sp / cp) * k[5]
        m1 = (sy / cp) * k[3] + cy * k[4] + (sy * sp / cp) * k[5]
        m2 = k[5]
        w = (
            k[0] - K_v[0] * v[0],
            k[1] - K_v[1] * v[1],
            k[2] - K_v[2] * v[2] + cfg.gravity * self.m_hat,
            m0 - K_v[3] * v[3],
            m1 - K_v[4] * v[4],
            m2 - K_v[5] * v[5],
        )
        return agent_wrench(rotate_rpy(x_o[3:], offset), w)

    @property
    def set_point(self) -> np.ndarray | None:
        """x_od, the moving-average set point (None before the first observation)."""
        return None if self._x_od is None else np.array(self._x_od)
