"""The follower's adaptive stiffness controller (the paper's Section V.A-V.B, eq. (12)-(14))."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..jit import kernel
from ..spatial import agent_wrench_into
from .observation import FOLLOWER_LAYOUT, ObservationLayout, check_agent_observation

__all__ = ["FollowerConfig", "AdaptiveStiffnessFollower", "follower_law", "STATE_SIZE", "GAIN_SIZE"]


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
        estimate_bounds: (low, high) kg, ours, not the paper's: (13) with the estimate projected
            onto [low, high] (see :class:`AdaptiveStiffnessFollower`). Default (0, 0.1): a mass is
            not negative, and 0.1 kg per follower is 4x the default slab's share (0.025 kg) while
            keeping what the followers push up at the bound (N_f g high = 1.96 N for two) within
            what the leader can press down through its wrist (7.66 N, :mod:`coopenv.sim.workspace`).
            A heavier object is still carried: each estimate stops at the bound and the leader
            takes the rest. None: the paper's law as written (:meth:`paper_law`), whose estimate
            is a vertical spring without bound.
    """

    stiffness: float | tuple = 1.0
    damping: float | tuple = (1.0, 1.0, 1.0, 0.1, 0.1, 0.1)
    adaptation_gain: float = 10.0
    set_point_time_constant: float = 0.5
    initial_estimate: float = 0.0
    gravity: float = 9.81
    estimate_bounds: tuple[float, float] | None = (0.0, 0.1)

    @classmethod
    def paper_law(cls, **kwargs) -> FollowerConfig:
        """The paper's (13) as written: no projection of the estimate (other fields as given)."""
        return cls(estimate_bounds=None, **kwargs)

    def __post_init__(self):
        _diag6(self.stiffness, "stiffness")
        _diag6(self.damping, "damping")
        for name in ("adaptation_gain", "set_point_time_constant", "gravity"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if not (isinstance(self.initial_estimate, (int, float)) and np.isfinite(self.initial_estimate)):
            raise ValueError(f"initial_estimate must be a finite number, got {self.initial_estimate!r}")
        b = self.estimate_bounds
        if b is not None:
            if not (isinstance(b, (tuple, list)) and len(b) == 2 and all(isinstance(x, (int, float)) for x in b)
                    and math.isfinite(b[0]) and math.isfinite(b[1]) and b[0] < b[1]):
                raise ValueError(f"estimate_bounds must be None or (low, high) with low < high, got {b!r}")
            if not b[0] <= self.initial_estimate <= b[1]:
                raise ValueError(f"initial_estimate {self.initial_estimate!r} lies outside estimate_bounds {b!r}")


#: Layout of a follower's adaptive state: [m_hat, t_prev, started, x_od (6)].
STATE_SIZE = 9
#: Layout of a follower's gains: [K_x (6), K_v (6), Gamma, g, tau, m_low, m_high] (the bounds
#: -inf, inf for the paper's law).
GAIN_SIZE = 17

# Offsets of the agent fields every observation layout starts with (FOLLOWER_LAYOUT's order).
_T, _P, _V, _OFFSET = FOLLOWER_LAYOUT.slice("t").start, FOLLOWER_LAYOUT.slice("p_o").start, \
    FOLLOWER_LAYOUT.slice("v_o").start, FOLLOWER_LAYOUT.slice("grasp_offset").start


@kernel
def follower_law(obs, gains, state, out):
    """Eq. (12)-(14) for one follower: fills ``out`` with u_fi and advances ``state`` (m_hat,
    the time of the last call, the set point x_od). Returns False at the Euler singularity
    (|cos pitch| < 1e-9, Assumption 1); ``out`` is then scratch.

    (13): m_hat -= Gamma g v_z dt, then clipped to [m_low, m_high] (the projection; no-op for the
    paper's law, whose bounds are infinite); set point: x_od += (1 - exp(-dt / tau)) (x_o - x_od), angles
    wrapped; object wrench w = Y_o m_hat + J_or^-T K_x dx - K_v v_o; u_fi = J_oi^-T w.
    """
    t = obs[_T]
    two_pi = 2.0 * math.pi
    if state[2] == 0.0 or t < state[1]:
        for i in range(6):
            state[3 + i] = obs[_P + i]
        state[2] = 1.0
        dt = 0.0
    else:
        dt = t - state[1]
    state[1] = t
    gamma_gain, g, tau = gains[12], gains[13], gains[14]
    state[0] = min(max(state[0] - gamma_gain * g * obs[_V + 2] * dt, gains[15]), gains[16])
    alpha = 1.0 - math.exp(-dt / tau)
    k = out  # K_x dx, kept in the output until the wrench overwrites it
    for i in range(6):
        x = obs[_P + i]
        d = x - state[3 + i]
        if i >= 3:
            d = (d + math.pi) % two_pi - math.pi
            state[3 + i] = (state[3 + i] + alpha * d + math.pi) % two_pi - math.pi
            dx = (state[3 + i] - x + math.pi) % two_pi - math.pi
        else:
            state[3 + i] += alpha * d
            dx = state[3 + i] - x
        k[i] = gains[i] * dx
    pitch, yaw = obs[_P + 4], obs[_P + 5]
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    if abs(cp) < 1e-9:
        return False
    # T(eta)^-T applied to the angular stiffness term
    m0 = (cy / cp) * k[3] - sy * k[4] + (cy * sp / cp) * k[5]
    m1 = (sy / cp) * k[3] + cy * k[4] + (sy * sp / cp) * k[5]
    m2 = k[5]
    v = obs[_V:_V + 6]
    # the object wrench (written over K_x dx in place), then u_fi = J_oi^-T w
    out[0] = k[0] - gains[6] * v[0]
    out[1] = k[1] - gains[7] * v[1]
    out[2] = k[2] - gains[8] * v[2] + g * state[0]
    out[3] = m0 - gains[9] * v[3]
    out[4] = m1 - gains[10] * v[4]
    out[5] = m2 - gains[11] * v[5]
    agent_wrench_into(obs[_P + 3:_P + 6], obs[_OFFSET:_OFFSET + 3], out, out)
    return True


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
    * Projection (ours, on by default; ``FollowerConfig.paper_law()`` turns it off): the update
      (13) is projected onto [m_low, m_high], gamma_hat_dot = Proj(-Gamma Y_o^T v_o): zero when the
      estimate sits at a bound and the update points out of it. Why: integrating (13) gives
      m_hat = m_hat(0) - Gamma g (z_o - z_o(0)), so the paper's followers are a vertical spring of
      N_f Gamma g^2 (1925 N/m for two followers at Gamma = 10): a leader limited to 60 N can move
      the object by at most 3 cm. No linear law on the object's motion alone avoids this (the
      estimate's steady state must depend on the height, or it would not adapt at all); the
      projection bounds the spring's force instead: once an estimate sits at a bound, a further
      height change adds nothing, so the leader's share stays below
      max(m_o g - N_f g m_low, N_f g m_high - m_o g) (0.49 N up, 1.47 N down for the default team
      and slab) at any height, past a band of Delta z = (m_high - m_low) / (Gamma g) (1 mm).
      Within the bounds (the paper's run never reaches them) the law is (13) exactly.
      Passivity is kept (the argument of Theorem 1): with V = 1/2 v_o^T M_o v_o + 1/2 Delta x^T K_x
      Delta x + sum_i 1/(2 Gamma) (gamma_hat_i - gamma_i)^2 and each follower's share gamma_i in
      [m_low, m_high], projection changes V_dot by sum_i (gamma_hat_i - gamma_i) (Proj(tau_i) -
      tau_i) / Gamma, and each term is <= 0: it is nonzero only at a bound with tau_i pointing out,
      where gamma_hat_i - gamma_i has tau_i's sign and Proj(tau_i) - tau_i = -tau_i. So V_dot is
      at most the paper's, -v_o^T K_v v_o + v_o^T u_L: the followers stay passive from the
      leader's wrench to the object's twist and, with u_L = 0, the object comes to rest
      (Theorem 1), with estimates that are bounded whatever the leader does.
    * Wrench, eq. (14) per agent: the paper writes J_oi^-1 and J_or^-1; the wrench mapping and its
      own Lyapunov proof (V_dot = v_o^T G_f^T u_f ...) need the inverse transposes, which is what
      is applied here. The robot's own gravity g_fi is added by the actuation layer.

    Observation in (``layout``: default None, a FOLLOWER_LAYOUT or a LEADER_LAYOUT observation; or
    any layout that starts with FOLLOWER_LAYOUT's fields), wrench out. The law itself is the
    compiled :func:`follower_law`; the team loop runs the same function for all followers at once,
    on this object's :attr:`state` array.
    """

    config: FollowerConfig = field(default_factory=FollowerConfig)
    layout: ObservationLayout | None = None

    def __post_init__(self):
        for name, _ in FOLLOWER_LAYOUT.fields:
            if self.layout is not None and (
                name not in self.layout._slices or self.layout.slice(name) != FOLLOWER_LAYOUT.slice(name)
            ):
                raise ValueError(f"layout: the follower needs {name!r} where FOLLOWER_LAYOUT has it")
        self.K_x = _diag6(self.config.stiffness, "stiffness")
        self.K_v = _diag6(self.config.damping, "damping")
        cfg = self.config
        low, high = cfg.estimate_bounds if cfg.estimate_bounds is not None else (-math.inf, math.inf)
        scalars = [cfg.adaptation_gain, cfg.gravity, cfg.set_point_time_constant, low, high]
        self.gains = np.concatenate((self.K_x, self.K_v, scalars))
        self.state = np.zeros(STATE_SIZE)
        self.reset()

    def reset(self) -> None:
        self.state[:] = 0.0
        self.state[0] = float(self.config.initial_estimate)

    def bind_state(self, state: np.ndarray) -> None:
        """Keep the adaptive state in ``state`` (a row of a team's array); values are copied."""
        if state.shape != (STATE_SIZE,):
            raise ValueError(f"state must have shape ({STATE_SIZE},), got {state.shape}")
        state[:] = self.state
        self.state = state

    @property
    def m_hat(self) -> float:
        """gamma_hat_o, the weight estimate in kg."""
        return float(self.state[0])

    def act(self, obs) -> np.ndarray:
        o = check_agent_observation(obs, "AdaptiveStiffnessFollower", self.layout)
        out = np.empty(6)
        if not follower_law(o, self.gains, self.state, out):
            raise ValueError(f"object pitch {o[5]!r} is at the roll-pitch-yaw singularity (Assumption 1)")
        return out

    @property
    def set_point(self) -> np.ndarray | None:
        """x_od, the moving-average set point (None before the first observation)."""
        return None if self.state[2] == 0.0 else self.state[3:].copy()
