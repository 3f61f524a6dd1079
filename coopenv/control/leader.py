"""The leader's prescribed performance controller (the seed's Section V.D, eq. (16)-(22))."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..spatial import agent_wrench, rotate_rpy
from ..stl.funnels import FunnelSchedule, paper_funnel_schedule
from .observation import FOLLOWER_LAYOUT, ObservationLayout

__all__ = ["LeaderConfig", "PrescribedPerformanceLeader", "performance_transform"]


@dataclass(frozen=True)
class LeaderConfig:
    """Gains and funnels of the PPC leader (position funnels come from the schedule).

    Attributes:
        c1: gain of the reference velocity (19) (default 1, the authors').
        c2: gain of the force part of the wrench (22) (default 25: the leader drags three 28 kg
            robots, so the authors' c2 = 1 in N gives too little force here).
        c2_rotation: gain of the moment part of (22) (default 0.5). The object's rotation is
            carried through the light wrists (joint 5 inertia ~2e-4 kg m^2); at 240 Hz a moment
            gain of the force's size drives those modes unstable and saturates the wrist joints.
        orientation_gamma_0, orientation_gamma_inf, orientation_decay: the orientation funnels
            gamma_eta(t) around the start orientation (default 0.6 rad -> 0.15 rad at 0.3 1/s).
        velocity_gamma_0, velocity_gamma_inf, velocity_decay: the linear velocity funnels
            gamma_v(t) of Step II, restarted at every switch of the schedule (default 2.0 -> 0.6 m/s
            at 0.3 1/s).
        angular_velocity_gamma_0, angular_velocity_gamma_inf: the angular velocity funnels
            (default 3.0 -> 1.5 rad/s, same decay).
        reference_width: None (default) to use eq. (19) as written, or a width gamma_ref (m): then
            the position axes use c1 (gamma / gamma_ref)^2. For small errors (19) is
            v_r ~ -4 c1 e / gamma^2, so with a fixed c1 the loop's bandwidth grows as the funnel
            shrinks: fine for the paper's 3 m funnels, unstable for the 2-5 cm funnels compiled
            from tight tasks. With gamma_ref = 3 m every funnel gets the bandwidth the paper's
            settled funnel has (4 c1 / 9 1/s).
        saturation: |xi| is clipped to 1 - saturation before the transform (default 1e-3), so an
            error that reaches its funnel gives a large finite command, counted as a violation.
        max_force, max_moment: clip of the commanded wrench (default 60 N, 6 N m).
    """

    c1: float = 1.0
    c2: float = 25.0
    c2_rotation: float = 0.5
    reference_width: float | None = None
    orientation_gamma_0: float = 0.6
    orientation_gamma_inf: float = 0.15
    orientation_decay: float = 0.3
    velocity_gamma_0: float = 2.0
    velocity_gamma_inf: float = 0.6
    velocity_decay: float = 0.3
    angular_velocity_gamma_0: float = 3.0
    angular_velocity_gamma_inf: float = 1.5
    saturation: float = 1e-3
    max_force: float = 60.0
    max_moment: float = 6.0

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if name == "reference_width" and v is None:
                continue
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if (
            self.orientation_gamma_0 < self.orientation_gamma_inf
            or self.velocity_gamma_0 < self.velocity_gamma_inf
            or self.angular_velocity_gamma_0 < self.angular_velocity_gamma_inf
        ):
            raise ValueError("funnels need gamma_0 >= gamma_inf")
        if not self.saturation < 1:
            raise ValueError(f"saturation must be in (0, 1), got {self.saturation!r}")


def performance_transform(xi: np.ndarray, saturation: float):
    """epsilon(xi) = ln((1 + xi)/(1 - xi)) and r(xi) = 2/(1 - xi^2), with xi clipped inside (-1, 1).

    Returns (epsilon, r, violated) where ``violated`` marks |xi| >= 1 before clipping."""
    violated = np.abs(xi) >= 1.0
    lim = 1.0 - saturation
    x = np.minimum(np.maximum(xi, -lim), lim)
    return np.log((1.0 + x) / (1.0 - x)), 2.0 / (1.0 - x * x), violated


@dataclass
class PrescribedPerformanceLeader:
    """u_l = J_ol^-T ( -c2 gamma_v^-1 r_v eps_v ), after the reference velocity (19).

    (c2 is diagonal here: ``c2`` on the force, ``c2_rotation`` on the moment.)

    Step I: e_x = x_o - x_d, xi_x = gamma_x^-1 e_x, v_r = -c1 J_or gamma_x^-1 r_x eps_x (19).
    Step II: e_v = v_o - v_r, xi_v = gamma_v^-1 e_v (20)-(21).
    Step III: the object wrench -c2 gamma_v^-1 r_v eps_v (22), mapped to the leader's grasp with
    J_ol^-T (the paper writes J_ol^-1; a wrench maps through the inverse transpose, see
    :mod:`coopenv.spatial`).

    The position target and funnel gamma(t) come from a :class:`FunnelSchedule` (the paper's by
    default, or one compiled from an STL formula); the orientation is held at its start value.
    When an error reaches its funnel the transform is undefined: xi is saturated strictly inside
    (-1, 1) and the sample counted in ``violations``; the output is always finite.
    """

    schedule: FunnelSchedule = field(default_factory=paper_funnel_schedule)
    config: LeaderConfig = field(default_factory=LeaderConfig)
    layout: ObservationLayout = FOLLOWER_LAYOUT

    def __post_init__(self):
        if not isinstance(self.schedule, FunnelSchedule):
            raise TypeError(f"schedule must be a FunnelSchedule, got {type(self.schedule).__name__}")
        self.reset()

    def reset(self) -> None:
        self.eta_d: np.ndarray | None = None
        self.violations = 0
        self.max_ratio = 0.0
        self.last = {}

    def _widths(self, t: float):
        """The active segment and the funnel widths (position, orientation, linear and angular
        velocity) at time t; the velocity funnels restart at every switch."""
        cfg = self.config
        seg = self.schedule.segments[self.schedule.index(t)]
        g_p = (seg.gamma_0 - seg.gamma_inf) * math.exp(-seg.decay * (t - seg.t_start)) + seg.gamma_inf
        g_eta = (cfg.orientation_gamma_0 - cfg.orientation_gamma_inf) * math.exp(-cfg.orientation_decay * t) + cfg.orientation_gamma_inf
        decay = math.exp(-cfg.velocity_decay * max(t - seg.t_start, 0.0))
        g_v = (cfg.velocity_gamma_0 - cfg.velocity_gamma_inf) * decay + cfg.velocity_gamma_inf
        g_w = (cfg.angular_velocity_gamma_0 - cfg.angular_velocity_gamma_inf) * decay + cfg.angular_velocity_gamma_inf
        return seg, g_p, g_eta, g_v, g_w

    def funnels(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d, gamma_x, gamma_v) at time t."""
        seg, g_p, g_eta, g_v, g_w = self._widths(t)
        eta_d = self.eta_d if self.eta_d is not None else (0.0, 0.0, 0.0)
        x_d = np.array((*seg.target, *eta_d))
        return x_d, np.array((g_p, g_p, g_p, g_eta, g_eta, g_eta)), np.array((g_v, g_v, g_v, g_w, g_w, g_w))

    def act(self, obs) -> np.ndarray:
        L = self.layout
        o = L.check(obs, "PrescribedPerformanceLeader").tolist()  # scalar math: 6-vectors are too
        cfg = self.config  # small for numpy's per-call overhead
        t = o[L.slice("t").start]
        i_p, i_eta, i_v, i_g = (L.slice(n).start for n in ("p_o", "eta_o", "v_o", "grasp_offset"))
        p, eta, v, offset = o[i_p : i_p + 3], o[i_eta : i_eta + 3], o[i_v : i_v + 6], o[i_g : i_g + 3]
        if self.eta_d is None:
            self.eta_d = np.array(eta)
        seg, g_p, g_eta, g_v, g_w = self._widths(t)
        lim = 1.0 - cfg.saturation
        # (16), (18): normalised pose error; (19): q = gamma_x^-1 r_x eps_x
        e = [p[0] - seg.target[0], p[1] - seg.target[1], p[2] - seg.target[2]]
        e += [(eta[i] - self.eta_d[i] + math.pi) % (2 * math.pi) - math.pi for i in range(3)]
        gamma = (g_p, g_p, g_p, g_eta, g_eta, g_eta)
        q = [0.0] * 6
        ratio = 0.0
        for i in range(6):
            xi = e[i] / gamma[i]
            if i < 3 and abs(xi) > ratio:
                ratio = abs(xi)
            eps, r = _transform(xi, lim)
            q[i] = r * eps / gamma[i]
        # (19): v_r = -c1 J_or q, J_or = diag(I, T(eta))
        c1p = cfg.c1 if cfg.reference_width is None else cfg.c1 * (g_p / cfg.reference_width) ** 2
        cp, sp, cy, sy = math.cos(eta[1]), math.sin(eta[1]), math.cos(eta[2]), math.sin(eta[2])
        v_r = (
            -c1p * q[0], -c1p * q[1], -c1p * q[2],
            -cfg.c1 * (cy * cp * q[3] - sy * q[4]),
            -cfg.c1 * (sy * cp * q[3] + cy * q[4]),
            -cfg.c1 * (-sp * q[3] + q[5]),
        )
        # (20)-(22): velocity error, its transform, the object wrench (force and moment gains)
        gamma_v = (g_v, g_v, g_v, g_w, g_w, g_w)
        w = [0.0] * 6
        xi_v = [0.0] * 6
        for i in range(6):
            xi_v[i] = (v[i] - v_r[i]) / gamma_v[i]
            eps, r = _transform(xi_v[i], lim)
            gain, cap = (cfg.c2, cfg.max_force) if i < 3 else (cfg.c2_rotation, cfg.max_moment)
            w[i] = min(max(-gain * r * eps / gamma_v[i], -cap), cap)
        if ratio > self.max_ratio:
            self.max_ratio = ratio
        if ratio >= 1.0:
            self.violations += 1
        self.last = {"e": e, "gamma": gamma, "xi_v": xi_v, "v_r": v_r}
        return agent_wrench(rotate_rpy(eta, offset), w)


def _transform(xi: float, lim: float) -> tuple[float, float]:
    """Scalar epsilon and r of :func:`performance_transform`, xi clipped to [-lim, lim]."""
    x = lim if xi > lim else (-lim if xi < -lim else xi)
    return math.log((1.0 + x) / (1.0 - x)), 2.0 / (1.0 - x * x)

