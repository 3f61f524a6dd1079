"""The leader's prescribed performance controller (the paper's Section V.D, eq. (16)-(22))."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import IntEnum

import numpy as np

from ..jit import kernel
from ..spatial import agent_wrench_into
from ..stl.funnels import FunnelSchedule, paper_funnel_schedule
from ..validation import check_non_negative, check_positive
from .observation import FOLLOWER_LAYOUT, ObservationLayout, check_agent_observation

__all__ = [
    "LeaderConfig",
    "PrescribedPerformanceLeader",
    "performance_transform",
    "ppc_law",
    "default_leader_config",
    "COMPILED_FUNNEL_LEADER",
    "TRACKING_REFERENCE_WIDTH",
    "LeaderGain",
    "pack_leader_gains",
    "LEADER_GAIN_SIZE",
]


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
        max_lift_force, max_press_force: tighter clips of the force's upward and downward
            components (N), or None (default: ``max_force``; :data:`COMPILED_FUNNEL_LEADER` 1.2 and
            6.0, 80 % of what one arm can add). A vertical force on the object reaches the leader's edge grasp with
            the moment p_l/o x f, and both load the wrist pitch joint (2 N m, two thirds of it
            holding the arm's own distal links): past what the joint has left it saturates, the
            torque J^T u is not produced, and the base/arm null-space motion it was to avoid
            shakes the arm. The measured capacity of one arm
            (:func:`coopenv.sim.workspace.vertical_workspace`) is 1.54 N up and 7.66 N down at
            every reachable height.
        start_delay: the leader applies no wrench before this time (s; default 0.6, ours; 0 is
            the paper's leader as written): the followers learn the weight of an object at rest
            meanwhile
            (:attr:`~coopenv.control.FollowerConfig.learning_time`); a leader that moves it from
            the first instant is read by them as part of the weight.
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
    max_lift_force: float | None = None
    max_press_force: float | None = None
    start_delay: float = 0.6

    def __post_init__(self):
        check_non_negative("start_delay", self.start_delay)
        for name in self.__dataclass_fields__:
            if name != "start_delay":
                optional = name in ("reference_width", "max_lift_force", "max_press_force")
                check_positive(name, getattr(self, name), allow_none=optional)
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


#: Layout of the leader's state: [started, eta_d (3), violations, max_ratio].
LEADER_STATE_SIZE = 6
#: Layout of the leader's last-call record: e (6), gamma (6), xi_v (6), v_r (6).
LAST_SIZE = 24

_T, _P, _V, _OFFSET = (
    FOLLOWER_LAYOUT.slice("t").start,
    FOLLOWER_LAYOUT.slice("p_o").start,
    FOLLOWER_LAYOUT.slice("v_o").start,
    FOLLOWER_LAYOUT.slice("grasp_offset").start,
)


class LeaderGain(IntEnum):
    """Named slots of the PPC leader's gain vector: :func:`pack_leader_gains` writes every one
    and :func:`ppc_law` reads every one."""

    C1 = 0
    C2 = 1
    C2_ROTATION = 2
    REFERENCE_WIDTH = 3  #: 0: eq. (19) as written
    ORIENTATION_GAMMA_0 = 4
    ORIENTATION_GAMMA_INF = 5
    ORIENTATION_DECAY = 6
    VELOCITY_GAMMA_0 = 7
    VELOCITY_GAMMA_INF = 8
    VELOCITY_DECAY = 9
    ANGULAR_VELOCITY_GAMMA_0 = 10
    ANGULAR_VELOCITY_GAMMA_INF = 11
    SATURATION = 12
    MAX_FORCE = 13
    MAX_MOMENT = 14
    MAX_LIFT_FORCE = 15
    MAX_PRESS_FORCE = 16
    START_DELAY = 17


#: Size of the leader's gain vector (:class:`LeaderGain`).
LEADER_GAIN_SIZE = LeaderGain.START_DELAY + 1


def pack_leader_gains(cfg: LeaderConfig) -> np.ndarray:
    """The gain vector of :func:`ppc_law`, slot by slot (:class:`LeaderGain`)."""
    G = LeaderGain
    v = np.full(LEADER_GAIN_SIZE, np.nan)
    v[G.C1], v[G.C2], v[G.C2_ROTATION] = cfg.c1, cfg.c2, cfg.c2_rotation
    v[G.REFERENCE_WIDTH] = cfg.reference_width or 0.0
    v[G.ORIENTATION_GAMMA_0] = cfg.orientation_gamma_0
    v[G.ORIENTATION_GAMMA_INF] = cfg.orientation_gamma_inf
    v[G.ORIENTATION_DECAY] = cfg.orientation_decay
    v[G.VELOCITY_GAMMA_0] = cfg.velocity_gamma_0
    v[G.VELOCITY_GAMMA_INF] = cfg.velocity_gamma_inf
    v[G.VELOCITY_DECAY] = cfg.velocity_decay
    v[G.ANGULAR_VELOCITY_GAMMA_0] = cfg.angular_velocity_gamma_0
    v[G.ANGULAR_VELOCITY_GAMMA_INF] = cfg.angular_velocity_gamma_inf
    v[G.SATURATION] = cfg.saturation
    v[G.MAX_FORCE] = cfg.max_force
    v[G.MAX_MOMENT] = cfg.max_moment
    v[G.MAX_LIFT_FORCE] = cfg.max_force if cfg.max_lift_force is None else min(cfg.max_lift_force, cfg.max_force)
    v[G.MAX_PRESS_FORCE] = cfg.max_force if cfg.max_press_force is None else min(cfg.max_press_force, cfg.max_force)
    v[G.START_DELAY] = cfg.start_delay
    return v


def _segment_table(schedule: FunnelSchedule) -> np.ndarray:
    """(S, 8): t_start, target (3), gamma_0, gamma_inf, decay, settle (0: exponential) of each segment."""
    return np.array(
        [(s.t_start, *s.target, s.gamma_0, s.gamma_inf, s.decay, s.settle or 0.0) for s in schedule.segments],
        dtype=float,
    )


@kernel
def _transform(xi, lim):
    """Scalar epsilon and r of :func:`performance_transform`, xi clipped to [-lim, lim]."""
    x = lim if xi > lim else (-lim if xi < -lim else xi)
    return math.log((1.0 + x) / (1.0 - x)), 2.0 / (1.0 - x * x)


@kernel
def ppc_law(obs, segments, cfg, state, last, out):
    """Eq. (16)-(22) for one leader: fills ``out`` with u_l, updates ``state`` (the held
    orientation eta_d, the violation count, the largest |e_i| / gamma_i) and ``last``.

    Segment i of the schedule is active on (t*_i, t*_{i+1}] (the first also at t*_0).
    """
    t = obs[_T]
    if state[0] == 0.0:
        state[1], state[2], state[3] = obs[_P + 3], obs[_P + 4], obs[_P + 5]
        state[0] = 1.0
    # the active segment and the funnel widths; the velocity funnels restart at every switch
    s = 0
    while s + 1 < segments.shape[0] and segments[s + 1, 0] < t:
        s += 1
    t0 = segments[s, 0]
    if segments[s, 7] > 0.0:  # planned (cosine) funnel, see FunnelSegment
        u = min(max((t - t0) / segments[s, 7], 0.0), 1.0)
        g_p = (segments[s, 4] - segments[s, 5]) * 0.5 * (1.0 + math.cos(math.pi * u)) + segments[s, 5]
    else:
        g_p = (segments[s, 4] - segments[s, 5]) * math.exp(-segments[s, 6] * (t - t0)) + segments[s, 5]
    G = LeaderGain
    g_eta = (cfg[G.ORIENTATION_GAMMA_0] - cfg[G.ORIENTATION_GAMMA_INF]) * math.exp(-cfg[G.ORIENTATION_DECAY] * t) \
        + cfg[G.ORIENTATION_GAMMA_INF]
    decay = math.exp(-cfg[G.VELOCITY_DECAY] * max(t - t0, 0.0))
    g_v = (cfg[G.VELOCITY_GAMMA_0] - cfg[G.VELOCITY_GAMMA_INF]) * decay + cfg[G.VELOCITY_GAMMA_INF]
    g_w_inf = cfg[G.ANGULAR_VELOCITY_GAMMA_INF]
    g_w = (cfg[G.ANGULAR_VELOCITY_GAMMA_0] - g_w_inf) * decay + g_w_inf
    lim = 1.0 - cfg[G.SATURATION]
    two_pi = 2.0 * math.pi
    # (16), (18): normalised pose error; (19): q = gamma_x^-1 r_x eps_x (kept in v_r's slots)
    q = last[18:24]
    ratio = 0.0
    for i in range(6):
        if i < 3:
            e = obs[_P + i] - segments[s, 1 + i]
            gamma = g_p
        else:
            e = (obs[_P + i] - state[i - 2] + math.pi) % two_pi - math.pi
            gamma = g_eta
        last[i], last[6 + i] = e, gamma
        xi = e / gamma
        if i < 3 and abs(xi) > ratio:
            ratio = abs(xi)
        eps, r = _transform(xi, lim)
        q[i] = r * eps / gamma
    # (19): v_r = -c1 J_or q, J_or = diag(I, T(eta))
    c1 = cfg[G.C1]
    width = cfg[G.REFERENCE_WIDTH]
    c1p = c1 if width == 0.0 else c1 * (g_p / width) ** 2
    pitch, yaw = obs[_P + 4], obs[_P + 5]
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    q3, q4, q5 = q[3], q[4], q[5]
    last[18], last[19], last[20] = -c1p * q[0], -c1p * q[1], -c1p * q[2]
    last[21] = -c1 * (cy * cp * q3 - sy * q4)
    last[22] = -c1 * (sy * cp * q3 + cy * q4)
    last[23] = -c1 * (-sp * q3 + q5)
    # (20)-(22): velocity error, its transform, the object wrench (force and moment gains)
    w = out  # the object wrench, mapped to the grasp in place below
    for i in range(6):
        gv = g_v if i < 3 else g_w
        xi_v = (obs[_V + i] - last[18 + i]) / gv
        last[12 + i] = xi_v
        eps, r = _transform(xi_v, lim)
        gain, cap = (cfg[G.C2], cfg[G.MAX_FORCE]) if i < 3 else (cfg[G.C2_ROTATION], cfg[G.MAX_MOMENT])
        wi = -gain * r * eps / gv
        w[i] = cap if wi > cap else (-cap if wi < -cap else wi)
    # the vertical force's own limits: what the leader's wrist can add up and down
    up, down = cfg[G.MAX_LIFT_FORCE], cfg[G.MAX_PRESS_FORCE]
    w[2] = up if w[2] > up else (-down if w[2] < -down else w[2])
    if t < cfg[G.START_DELAY]:  # no wrench yet: the followers learn the weight meanwhile
        for i in range(6):
            w[i] = 0.0
    if ratio > state[5]:
        state[5] = ratio
    if ratio >= 1.0:
        state[4] += 1.0
    # u_l = J_ol^-T w, in place
    agent_wrench_into(obs[_P + 3 : _P + 6], obs[_OFFSET : _OFFSET + 3], out, out)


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

    Observation in (``layout``: default None, a FOLLOWER_LAYOUT or a LEADER_LAYOUT observation; or
    any layout that starts with FOLLOWER_LAYOUT's fields), wrench out; the law is the compiled
    :func:`ppc_law`. :meth:`act_unchecked` skips the observation check, for callers (the team loop)
    whose observations are known to be finite.
    """

    schedule: FunnelSchedule = field(default_factory=paper_funnel_schedule)
    config: LeaderConfig = field(default_factory=LeaderConfig)
    layout: ObservationLayout | None = None

    def __post_init__(self):
        if not isinstance(self.schedule, FunnelSchedule):
            raise TypeError(f"schedule must be a FunnelSchedule, got {type(self.schedule).__name__}")
        for name, _ in FOLLOWER_LAYOUT.fields:
            if self.layout is not None and (
                name not in self.layout._slices or self.layout.slice(name) != FOLLOWER_LAYOUT.slice(name)
            ):
                raise ValueError(f"layout: the leader needs {name!r} where FOLLOWER_LAYOUT has it")
        self._segments = _segment_table(self.schedule)
        self._cfg = pack_leader_gains(self.config)
        self.state = np.zeros(LEADER_STATE_SIZE)
        self._last = np.zeros(LAST_SIZE)
        self.reset()

    def reset(self) -> None:
        self.state[:] = 0.0
        self._last[:] = 0.0

    @property
    def eta_d(self) -> np.ndarray | None:
        """The orientation held (the first observation's), None before it."""
        return self.state[1:4].copy() if self.state[0] else None

    @property
    def violations(self) -> int:
        """Calls at which a position error was on or outside its funnel."""
        return int(self.state[4])

    @property
    def max_ratio(self) -> float:
        """The largest |e_i| / gamma_i over the position axes so far."""
        return float(self.state[5])

    @property
    def last(self) -> dict:
        """The last call's pose error e, funnel widths gamma, normalised velocity error xi_v and
        reference velocity v_r (6 each)."""
        L = self._last
        return {"e": L[0:6].copy(), "gamma": L[6:12].copy(), "xi_v": L[12:18].copy(), "v_r": L[18:24].copy()}

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(segments, gains, state, last): the arrays :func:`ppc_law` reads and writes, for a
        caller that runs the law compiled inside its own kernel (the team loop). The state and
        record arrays are this leader's own, so its properties stay current."""
        return self._segments, self._cfg, self.state, self._last

    def act(self, obs) -> np.ndarray:
        return self.act_unchecked(check_agent_observation(obs, "PrescribedPerformanceLeader", self.layout))

    def act_unchecked(self, obs: np.ndarray) -> np.ndarray:
        """:meth:`act` for a float64 observation of the right shape, known to be finite."""
        out = np.empty(6)
        ppc_law(obs, self._segments, self._cfg, self.state, self._last, out)
        return out


#: The leader's gains for funnels compiled from a task (not the paper's hand-made ones).
#: The leader for funnels compiled from a formula: eq. (19) at the paper's settled bandwidth, and
#: vertical forces clipped at 80 % of what one arm can add (1.54 N up, 7.66 N down, measured by
#: :func:`coopenv.sim.workspace.vertical_workspace`; a test keeps the two in step).
COMPILED_FUNNEL_LEADER = LeaderConfig(reference_width=3.0, max_lift_force=1.2, max_press_force=6.0)
#: gamma_ref of a leader that tracks via-point funnels (coopenv.stl.planning: a detour or a corridor
#: cut into ~0.5 s funnels a few cm wide): the small-error bandwidth 4 c1 / gamma_ref^2 is ~8 1/s
#: against the 0.44 1/s of the reach funnels, so that the object keeps up with the moving target.
#: Chosen on training seeds 0-5 of avoid and until (steps outside a funnel: 6-8 % at 3 m, 0.4-2 %
#: at 1 m, 0-0.6 % at 0.7 m; mean effort 2.0 -> 3-4 N).
TRACKING_REFERENCE_WIDTH = 0.7

def default_leader_config(
    paper_funnels: bool, force_limit: float | None = None, moment_limit: float | None = None,
    tracking: bool = False,
) -> LeaderConfig:
    """The leader's gains for a funnel family and, if given, the wrench limits it acts under.

    The paper's eq. (19) for its own funnels; width-scaled c1 for compiled (tighter) funnels, with
    gamma_ref = :data:`TRACKING_REFERENCE_WIDTH` when ``tracking`` (a plan of via-point funnels). With
    limits below the config's own caps (an environment's ``leader_force_limit`` /
    ``leader_moment_limit``) the wrench (22) is clipped at them inside the law, not after it, and the
    force gain becomes c2 sqrt(F / max_force): 25 at the 60 N the gains were tuned for, 12.9 at the
    short tasks' 16 N. A gain that asks for 60 N of a 16 N leader saturates on every small velocity
    error: the force then switches between the limits, and with it the moment p_l/o x f its grasp
    must carry.
    """
    base = LeaderConfig() if paper_funnels else COMPILED_FUNNEL_LEADER
    if tracking and not paper_funnels:
        base = replace(base, reference_width=TRACKING_REFERENCE_WIDTH)
    if force_limit is None and moment_limit is None:
        return base
    force = base.max_force if force_limit is None else min(float(force_limit), base.max_force)
    moment = base.max_moment if moment_limit is None else min(float(moment_limit), base.max_moment)
    return replace(base, max_force=force, max_moment=moment, c2=base.c2 * math.sqrt(force / base.max_force))
