"""The follower's adaptive stiffness controller (the paper's Section V.A-V.B, eq. (12)-(14))."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from ..jit import kernel
from ..spatial import agent_wrench_into
from ..validation import check_non_negative, check_number, check_positive, is_number
from .observation import FOLLOWER_LAYOUT, ObservationLayout, check_agent_observation

__all__ = ["FollowerConfig", "AdaptiveStiffnessFollower", "follower_law", "FollowerState", "FollowerGain", "STATE_SIZE",
           "GAIN_SIZE"]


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
        estimate_bounds: (low, high) kg, or None (default): a fixed interval the estimate is
            clipped to after everything else. :meth:`fixed_projection` is the default of earlier
            releases ((13) onto [0, 0.1] kg, no band), which cannot estimate a share above it.
        band_fraction: delta of the settling band (default 0.03; 0 turns the band off).
            After the learning window the estimate follows (13) only inside
            [max(c - Delta, 0), c + Delta], Delta = delta c + band_floor, around the settled
            estimate c (see :class:`AdaptiveStiffnessFollower`). A lift or lowering by the leader
            then moves the estimate by at most Delta (plus c's slow drift) instead of Gamma g dz.
        band_floor: Delta_min in kg (default 2e-5, 0.4 % of the lightest share measured, 5 g).
        learning_time, quiet_speed, quiet_time: the learning window, in which (13) runs as
            written (unbanded, unprojected: the paper's vertical spring, so a push moves the object
            by force / (N_f Gamma g^2) and the estimate comes back when it ends) and c follows
            m_hat, lasts at least ``learning_time`` (default 0.3 s: the paper's law settles within
            ~0.25 s at Gamma = 10) and until the object's speed |pdot_o| has stayed below
            ``quiet_speed`` (default 2 mm/s) for ``quiet_time`` (default 0.2 s): the weight is
            learned on an object at rest, not on one a push or a leader is moving (the paper's and
            the compiled-funnel leaders wait 0.6 s for it,
            :attr:`~coopenv.control.LeaderConfig.start_delay`). The window closes once, by
            ``max_learning_time`` (default 2 s) at the latest, counted, like ``learning_time``,
            from the last moment the estimate was at or below zero: a mass is positive, so such an
            estimate says a force holds the object up (a leader pushing from the start), and the
            window goes on until it lets go.
        settle_time_constant: T_c (s) of the settled estimate's moving average of m_hat (default
            120: a 20 s lift moves c by at most delta 20 / 120 = 0.5 % of the share). c moves only
            while the object does, |pdot_o| >= ``settle_speed`` (default 0.5 mm/s, above most of the jitter
            of a slab the leader holds): an object held at rest is no evidence about the weight,
            and a settled estimate that followed m_hat through every hold would walk away by
            delta (1 - exp(-t_hold / T_c)) each lift.
        centre_moves_at_rest: False (default): c is held while the object is at rest (above).
            True, with ``window_clamped``: the band of release 0.2 (:meth:`band_v02`), kept to
            compare.
        window_clamped: False (default): (13) as written in the learning window. True: the
            estimate kept >= 0 there and the window closed by ``max_learning_time`` whatever the
            estimate (release 0.2): a push from the start is then learned as weight.
    """

    stiffness: float | tuple = 1.0
    damping: float | tuple = (1.0, 1.0, 1.0, 0.1, 0.1, 0.1)
    adaptation_gain: float = 10.0
    set_point_time_constant: float = 0.5
    initial_estimate: float = 0.0
    gravity: float = 9.81
    estimate_bounds: tuple[float, float] | None = None
    band_fraction: float = 0.03
    band_floor: float = 2e-5
    learning_time: float = 0.3
    settle_time_constant: float = 120.0
    quiet_speed: float = 2e-3
    quiet_time: float = 0.2
    max_learning_time: float = 2.0
    settle_speed: float = 5e-4
    centre_moves_at_rest: bool = False
    window_clamped: bool = False

    @classmethod
    def paper_law(cls, **kwargs) -> FollowerConfig:
        """The paper's (13) as written: no band, no projection of the estimate (other fields as given)."""
        return cls(estimate_bounds=None, band_fraction=0.0, **kwargs)

    @classmethod
    def band_v02(cls, **kwargs) -> FollowerConfig:
        """The settling band of release 0.2: its centre follows m_hat at rest too, and the learning
        window keeps the estimate >= 0 and closes by ``max_learning_time`` whatever it holds
        (lift-and-hold cycles walk the centre away, a push from the start is learned as weight)."""
        return cls(centre_moves_at_rest=True, window_clamped=True, **kwargs)

    @classmethod
    def fixed_projection(cls, high: float = 0.1, **kwargs) -> FollowerConfig:
        """(13) projected onto the fixed interval [0, high] kg and no band: the default of earlier
        releases, kept for comparison (it cannot estimate a share above ``high``)."""
        return cls(estimate_bounds=(0.0, high), band_fraction=0.0, **kwargs)

    def __post_init__(self):
        _diag6(self.stiffness, "stiffness")
        _diag6(self.damping, "damping")
        for name in ("adaptation_gain", "set_point_time_constant", "gravity", "settle_time_constant", "quiet_speed",
                     "settle_speed"):
            check_positive(name, getattr(self, name))
        check_number("initial_estimate", self.initial_estimate)
        for name in ("band_fraction", "band_floor", "learning_time", "quiet_time", "max_learning_time"):
            check_non_negative(name, getattr(self, name))
        for name in ("centre_moves_at_rest", "window_clamped"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be a bool, got {getattr(self, name)!r}")
        if self.band_fraction > 0 and self.initial_estimate < 0:
            raise ValueError(f"initial_estimate must be >= 0 with a band (a mass), got {self.initial_estimate!r}")
        b = self.estimate_bounds
        if b is not None:
            if not (isinstance(b, (tuple, list)) and len(b) == 2 and all(is_number(x) for x in b) and b[0] < b[1]):
                raise ValueError(f"estimate_bounds must be None or (low, high) with low < high, got {b!r}")
            if not b[0] <= self.initial_estimate <= b[1]:
                raise ValueError(f"initial_estimate {self.initial_estimate!r} lies outside estimate_bounds {b!r}")


class FollowerState(IntEnum):
    """Named slots of a follower's adaptive state (one row of the team's array)."""

    M_HAT = 0  #: gamma_hat_o = m_hat, the weight estimate applied (kg)
    T_PREV = 1  #: the time of the last call (s)
    STARTED = 2  #: 1 once the first observation was seen
    SET_POINT = 3  #: x_od, 6 slots: the moving-average set point
    SETTLED = 9  #: c, the settled estimate the band is centred on (kg)
    T_START = 10  #: the time of the first observation (s)
    LEARNING = 11  #: 1 while the learning window is open
    LAST_MOTION = 12  #: the last time the object's speed |pdot_o| reached QUIET_SPEED (s)


class FollowerGain(IntEnum):
    """Named slots of a follower's gain vector: :meth:`AdaptiveStiffnessFollower.pack_gains`
    writes every one and :func:`follower_law` reads every one."""

    K_X = 0  #: 6 slots, diagonal stiffness
    K_V = 6  #: 6 slots, diagonal damping
    GAMMA = 12  #: adaptation gain Gamma
    GRAVITY = 13  #: g of the regressor Y_o
    TAU = 14  #: set point time constant
    M_LOW = 15  #: fixed projection bounds (-inf, inf when off)
    M_HIGH = 16
    BAND_FRACTION = 17  #: delta of the band (0: no band)
    BAND_FLOOR = 18  #: Delta_min of the band (kg)
    LEARNING_TIME = 19  #: T_learn (s)
    SETTLE_TIME = 20  #: T_c (s)
    QUIET_SPEED = 21  #: speed |pdot_o| below which the object counts as at rest (m/s)
    QUIET_TIME = 22  #: how long it must be quiet to close the learning window (s)
    MAX_LEARNING_TIME = 23  #: the learning window closes by this time whatever the motion (s)
    CENTRE_AT_REST = 24  #: 1: the settled estimate moves at rest too (release 0.2); 0: only while the object moves
    WINDOW_CLAMPED = 25  #: 1: the window keeps m_hat >= 0 and closes whatever it holds (release 0.2)
    SETTLE_SPEED = 26  #: the settled estimate moves only while |pdot_o| reaches this (m/s)


#: Size of a follower's adaptive state (:class:`FollowerState`).
STATE_SIZE = FollowerState.LAST_MOTION + 1
#: Size of a follower's gain vector (:class:`FollowerGain`).
GAIN_SIZE = FollowerGain.SETTLE_SPEED + 1

# Offsets of the agent fields every observation layout starts with (FOLLOWER_LAYOUT's order).
_T, _P, _V, _OFFSET = FOLLOWER_LAYOUT.slice("t").start, FOLLOWER_LAYOUT.slice("p_o").start, \
    FOLLOWER_LAYOUT.slice("v_o").start, FOLLOWER_LAYOUT.slice("grasp_offset").start


@kernel
def weight_estimate_update(obs, gains, state, t, dt):
    """Eq. (13) over one step of ``dt`` for one follower, its band and learning window (see
    :func:`follower_law`): advances the estimate, the settled value and the window in ``state``
    and returns the new m_hat."""
    g = gains[FollowerGain.GRAVITY]
    step = -gains[FollowerGain.GAMMA] * g * obs[_V + 2] * dt  # (13) over dt
    m_hat = state[FollowerState.M_HAT]
    delta = gains[FollowerGain.BAND_FRACTION]
    if delta > 0.0:
        c = state[FollowerState.SETTLED]
        speed2 = obs[_V] * obs[_V] + obs[_V + 1] * obs[_V + 1] + obs[_V + 2] * obs[_V + 2]
        moving = speed2 >= gains[FollowerGain.QUIET_SPEED] * gains[FollowerGain.QUIET_SPEED]
        creeping = speed2 >= gains[FollowerGain.SETTLE_SPEED] * gains[FollowerGain.SETTLE_SPEED]
        clamped = gains[FollowerGain.WINDOW_CLAMPED] != 0.0
        if state[FollowerState.LEARNING] != 0.0:  # does the window close now?
            if moving:
                state[FollowerState.LAST_MOTION] = t
            if not clamped and m_hat <= 0.0:  # a force holds the object up: the window starts again
                state[FollowerState.T_START] = t
            elapsed = t - state[FollowerState.T_START]
            if (elapsed >= gains[FollowerGain.LEARNING_TIME]
                    and t - state[FollowerState.LAST_MOTION] >= gains[FollowerGain.QUIET_TIME]) \
                    or elapsed >= gains[FollowerGain.MAX_LEARNING_TIME]:
                state[FollowerState.LEARNING] = 0.0
        if state[FollowerState.LEARNING] != 0.0:
            m_hat = max(m_hat + step, 0.0) if clamped else m_hat + step
            c = m_hat
        else:
            half = delta * abs(c) + gains[FollowerGain.BAND_FLOOR]
            m_hat = min(max(m_hat + step, max(c - half, 0.0)), c + half)
            if creeping or gains[FollowerGain.CENTRE_AT_REST] != 0.0:
                c += (1.0 - math.exp(-dt / gains[FollowerGain.SETTLE_TIME])) * (m_hat - c)
        state[FollowerState.SETTLED] = c
    else:
        m_hat += step
    m_hat = min(max(m_hat, gains[FollowerGain.M_LOW]), gains[FollowerGain.M_HIGH])
    state[FollowerState.M_HAT] = m_hat
    return m_hat


@kernel
def follower_law(obs, gains, state, out):
    """Eq. (12)-(14) for one follower: fills ``out`` with u_fi and advances ``state`` (see
    :class:`FollowerState`). Returns False at the Euler singularity (|cos pitch| < 1e-9,
    Assumption 1); ``out`` is then scratch.

    (13): tau = -Gamma g v_z; with a band (BAND_FRACTION > 0) and after the learning window,
    m_hat += Proj_[lo, hi](tau) dt with [lo, hi] = [max(c - Delta, 0), c + Delta],
    Delta = delta c + Delta_min, and, while |pdot_o| >= SETTLE_SPEED (always with CENTRE_AT_REST),
    the settled estimate c += (1 - exp(-dt / T_c)) (m_hat - c); in the learning window
    m_hat += tau dt (kept >= 0 with WINDOW_CLAMPED), c = m_hat, and m_hat <= 0 restarts the window's
    clock (unless WINDOW_CLAMPED). Without a band: (13) as written.
    Then the fixed bounds [M_LOW, M_HIGH] (infinite for the paper's law). Set point:
    x_od += (1 - exp(-dt / tau)) (x_o - x_od), angles wrapped; object wrench
    w = Y_o m_hat + J_or^-T K_x dx - K_v v_o; u_fi = J_oi^-T w.
    """
    t = obs[_T]
    two_pi = 2.0 * math.pi
    sp = FollowerState.SET_POINT
    if state[FollowerState.STARTED] == 0.0 or t < state[FollowerState.T_PREV]:
        for i in range(6):
            state[sp + i] = obs[_P + i]
        state[FollowerState.STARTED] = 1.0
        state[FollowerState.T_START] = t
        state[FollowerState.LEARNING] = 1.0
        state[FollowerState.LAST_MOTION] = t
        state[FollowerState.SETTLED] = state[FollowerState.M_HAT]
        dt = 0.0
    else:
        dt = t - state[FollowerState.T_PREV]
    state[FollowerState.T_PREV] = t
    g = gains[FollowerGain.GRAVITY]
    m_hat = weight_estimate_update(obs, gains, state, t, dt)
    alpha = 1.0 - math.exp(-dt / gains[FollowerGain.TAU])
    k = out  # K_x dx, kept in the output until the wrench overwrites it
    for i in range(6):
        x = obs[_P + i]
        d = x - state[sp + i]
        if i >= 3:
            d = (d + math.pi) % two_pi - math.pi
            state[sp + i] = (state[sp + i] + alpha * d + math.pi) % two_pi - math.pi
            dx = (state[sp + i] - x + math.pi) % two_pi - math.pi
        else:
            state[sp + i] += alpha * d
            dx = state[sp + i] - x
        k[i] = gains[FollowerGain.K_X + i] * dx
    pitch, yaw = obs[_P + 4], obs[_P + 5]
    cp, sp_, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    if abs(cp) < 1e-9:
        return False
    # T(eta)^-T applied to the angular stiffness term
    m0 = (cy / cp) * k[3] - sy * k[4] + (cy * sp_ / cp) * k[5]
    m1 = (sy / cp) * k[3] + cy * k[4] + (sy * sp_ / cp) * k[5]
    m2 = k[5]
    v = obs[_V:_V + 6]
    kv = FollowerGain.K_V
    # the object wrench (written over K_x dx in place), then u_fi = J_oi^-T w
    out[0] = k[0] - gains[kv] * v[0]
    out[1] = k[1] - gains[kv + 1] * v[1]
    out[2] = k[2] - gains[kv + 2] * v[2] + g * m_hat
    out[3] = m0 - gains[kv + 3] * v[3]
    out[4] = m1 - gains[kv + 4] * v[4]
    out[5] = m2 - gains[kv + 5] * v[5]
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
    * The settling band (ours, on by default; ``FollowerConfig.paper_law()`` is (13) as written,
      ``FollowerConfig.fixed_projection()`` the fixed [0, 0.1] kg of earlier releases).
      Integrating (13) gives m_hat = m_hat(0) - Gamma g (z_o - z_o(0)): the paper's followers
      are a vertical spring of N_f Gamma g^2 (1925 N/m for two followers at Gamma = 10), so a
      leader that lifts the object 10 cm takes the estimate 9.8 kg away from the weight. No
      linear law on the object's motion avoids this: its steady state must depend on the height,
      or it would not adapt at all. So the estimate learns in two time scales:

      - learning (at least ``learning_time`` and until the object has been at rest for
        ``quiet_time``, ``max_learning_time`` at most, both counted from the last moment the
        estimate was at or below zero): (13) as written, and the settled estimate c = m_hat;
      - settled: gamma_hat_dot = Proj_B(-Gamma Y_o^T v_o) with B = [max(c - Delta, 0), c + Delta],
        Delta = delta c + Delta_min, and c_dot = (m_hat - c) / T_c while |pdot_o| >=
        ``settle_speed`` (c holds while the object is at rest). Inside B this is (13) exactly (the
        stiff spring that rejects fast disturbances); once m_hat reaches an edge, a further height
        change adds nothing, so the leader moves the object against the followers' damping alone,
        and the estimate stays within Delta of c (plus c's drift toward the edge while the object
        moves, Delta / T_c per second) whatever height the leader commands, and however long it
        holds each height (``docs/follower_band.py``: ten 1 cm lifts each held 55 s move the
        estimate 0.6 % of the share; the band of release 0.2, whose c moved at rest too, 11 %).

      Stability and passivity (the argument of Theorem 1), and its premise. With V as in (15),
      V = 1/2 v_o^T M v_o + 1/2 Delta x^T K_x Delta x + sum_i 1/(2 Gamma) (gamma_hat_i - gamma_i)^2,
      where gamma_i is follower i's share of the weight, the projection changes V_dot by
      sum_i (gamma_hat_i - gamma_i) (Proj(tau_i) - tau_i) / Gamma, tau_i = -Gamma g v_z. Each term
      is <= 0 whenever gamma_i lies in B_i: it is nonzero only at an edge with tau_i pointing out,
      where gamma_hat_i - gamma_i has tau_i's sign and Proj(tau_i) - tau_i = -tau_i. c does not
      enter V, and it moves toward m_hat, so B's edges never cross m_hat (m_hat stays in B). So
      V_dot <= -v_o^T K_v v_o - Delta x^T K_x Delta x / tau + v_o^T G_l^T u_l: the followers are
      passive from the leader's wrench to the object's twist and, with u_l = 0, V does not grow and
      the object comes to rest (LaSalle, as Theorem 1).

      The premise is gamma_i in B_i, which holds when the learning window saw the weight alone. A
      leader that pushes during the window breaks it where the followers cannot tell its force from
      weight (they sense the object's motion only): a steady push up weaker than the weight, or any
      press down, holds the object at rest exactly as another weight would. A push up stronger than
      the weight drives the estimate below zero, which no mass gives, so the window goes on until
      it ends and the weight is learned after it (tested). With gamma_i outside B_i the object
      drifts toward it, m_hat sits at the edge nearer gamma_i and c follows at delta c / T_c a
      second while the drift is above ``settle_speed``, so B_i reaches gamma_i after a finite time
      (the argument then applies), but slowly: a share 33 % off takes about half an hour. No faster
      re-centring is offered because, to the followers, such a drift looks like the leader's own
      lifts, which must not move c (see above). The cure is the protocol: the PPC leaders wait
      0.6 s (:attr:`~coopenv.control.LeaderConfig.start_delay`) and the ParallelEnv holds leader
      agents for ``leader_start_delay``; a push after the window leaves the estimate where it was
      (tested). The estimate is bounded by construction. In the learning window the law is (13),
      and Theorem 1 applies as written.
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
        self.gains = self.pack_gains(self.config)
        self.state = np.zeros(STATE_SIZE)
        self.reset()

    @staticmethod
    def pack_gains(cfg: FollowerConfig) -> np.ndarray:
        """The gain vector :func:`follower_law` reads, slot by slot (:class:`FollowerGain`)."""
        G = FollowerGain
        gains = np.full(GAIN_SIZE, np.nan)
        gains[G.K_X:G.K_X + 6] = _diag6(cfg.stiffness, "stiffness")
        gains[G.K_V:G.K_V + 6] = _diag6(cfg.damping, "damping")
        gains[G.GAMMA] = cfg.adaptation_gain
        gains[G.GRAVITY] = cfg.gravity
        gains[G.TAU] = cfg.set_point_time_constant
        gains[G.M_LOW], gains[G.M_HIGH] = cfg.estimate_bounds if cfg.estimate_bounds is not None else (-np.inf, np.inf)
        gains[G.BAND_FRACTION] = cfg.band_fraction
        gains[G.BAND_FLOOR] = cfg.band_floor
        gains[G.LEARNING_TIME] = cfg.learning_time
        gains[G.SETTLE_TIME] = cfg.settle_time_constant
        gains[G.QUIET_SPEED] = cfg.quiet_speed
        gains[G.QUIET_TIME] = cfg.quiet_time
        gains[G.MAX_LEARNING_TIME] = cfg.max_learning_time
        gains[G.CENTRE_AT_REST] = float(cfg.centre_moves_at_rest)
        gains[G.WINDOW_CLAMPED] = float(cfg.window_clamped)
        gains[G.SETTLE_SPEED] = cfg.settle_speed
        return gains

    def reset(self) -> None:
        self.state[:] = 0.0
        self.state[FollowerState.M_HAT] = float(self.config.initial_estimate)

    def bind_state(self, state: np.ndarray) -> None:
        """Keep the adaptive state in ``state`` (a row of a team's array); values are copied."""
        if state.shape != (STATE_SIZE,):
            raise ValueError(f"state must have shape ({STATE_SIZE},), got {state.shape}")
        state[:] = self.state
        self.state = state

    @property
    def m_hat(self) -> float:
        """gamma_hat_o, the weight estimate in kg."""
        return float(self.state[FollowerState.M_HAT])

    def act(self, obs) -> np.ndarray:
        o = check_agent_observation(obs, "AdaptiveStiffnessFollower", self.layout)
        out = np.empty(6)
        if not follower_law(o, self.gains, self.state, out):
            raise ValueError(f"object pitch {o[5]!r} is at the roll-pitch-yaw singularity (Assumption 1)")
        return out

    @property
    def set_point(self) -> np.ndarray | None:
        """x_od, the moving-average set point (None before the first observation)."""
        S = FollowerState
        return None if self.state[S.STARTED] == 0.0 else self.state[S.SET_POINT:S.SET_POINT + 6].copy()

    @property
    def settled_estimate(self) -> float:
        """c, the settled estimate the band is centred on (kg; equals m_hat without a band)."""
        return float(self.state[FollowerState.SETTLED]) if self.config.band_fraction > 0 else self.m_hat
