"""Configuration of the environments, one dataclass per concern."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar

from ..actuation import ActuationConfig
from ..control import FollowerConfig
from ..sim import PHYSICS_RATES, SceneConfig, WorldConfig
from ..sim.objects import PAPER_OBJECT_SIZE
from ..stl.monitor import REWARD_MODES
from ..team import TerminationConfig
from ..team.capacity import check_payload
from ..team.perturbation import PerturbationConfig
from ..validation import check_int, check_non_negative, check_number, check_positive, is_number

__all__ = ["RandomizationConfig", "PerturbationConfig", "FollowerRoleConfig", "LeaderRoleConfig", "ReleaseConfig",
           "EnvConfig", "ROLES",
           "FOLLOWER_ACTIONS", "LEADER_ACTIONS", "FOLLOWER_LAWS", "PHYSICS_RATES"]

#: the agents' roles, as agent names begin
ROLES = ("follower", "leader")
#: what a follower agent's action can mean (see :attr:`EnvConfig.follower_action`)
FOLLOWER_ACTIONS = ("residual", "damping", "wrench")
#: what a leader agent's action can mean (see :attr:`EnvConfig.leader_action`)
LEADER_ACTIONS = ("wrench", "force")
#: the observations' dtypes on offer (EnvConfig.observation_dtype)
OBSERVATION_DTYPES = ("float64", "float32")
#: the followers' adaptive law (see :attr:`EnvConfig.follower_law`)
FOLLOWER_LAWS = ("band", "band_v02", "projected", "paper")
#: the environments' control rate (Hz) when ``control_substeps`` is left to follow the physics rate
CONTROL_HZ = 20


@dataclass(frozen=True)
class RandomizationConfig:
    """Domain randomisation, drawn from the reset seed (all off by default).

    Attributes:
        mass_range: (low, high) kg of a uniform draw of the object mass, or None (use ``object_mass``).
        position_noise: half-width (m) of a uniform offset of the object's start position in x and y.
        yaw_noise: half-width (rad) of a uniform draw of the object's start yaw.
        grasp_radius_noise: half-width (m) of a uniform change of the grasp radius (the radial
            layout; in the perimeter layout the grasps move out from the edges' inset by the draw).
    """

    mass_range: tuple[float, float] | None = None
    position_noise: float = 0.0
    yaw_noise: float = 0.0
    grasp_radius_noise: float = 0.0

    def __post_init__(self):
        if self.mass_range is not None:
            lo, hi = self.mass_range
            if not (is_number(lo) and is_number(hi) and 0 < lo <= hi):
                raise ValueError(f"mass_range must be (low, high) with 0 < low <= high, got {self.mass_range!r}")
        for name in ("position_noise", "yaw_noise", "grasp_radius_noise"):
            check_non_negative(name, getattr(self, name))
        if self.grasp_radius_noise >= 0.2:
            raise ValueError(f"grasp_radius_noise must be below 0.2 m, got {self.grasp_radius_noise!r}")


class _RoleTerm:
    """What both roles' reward terms share: non-negative part weights (``_weights``, named in
    errors under ``_field``), positive units ``internal_scale`` and ``rest_speed``, and the squeeze
    and rest parts of the rate."""

    _field: ClassVar[str]
    _weights: ClassVar[tuple[str, ...]]

    def __post_init__(self):
        for name in self._weights:
            check_non_negative(f"{self._field}.{name}", getattr(self, name))
        for name in ("internal_scale", "rest_speed"):
            check_positive(f"{self._field}.{name}", getattr(self, name))

    def _squeeze_and_rest(self, internal_force: float, object_speed: float, idle: bool) -> float:
        return (self.internal * internal_force / self.internal_scale
                + (self.rest * object_speed / self.rest_speed if idle else 0.0))


@dataclass(frozen=True)
class FollowerRoleConfig(_RoleTerm):
    """The role term of a follower agent's reward in the ParallelEnv (off by default): what the
    paper asks of a follower (:mod:`coopenv.team.roles`), added to the team's STL reward.

    Per env step, follower i gets ``- weight * dt * (load * |s_i - 1| + internal * |f_int,i| /
    internal_scale + rest * idle * |pdot_o| / rest_speed)``, dt the control period (so the term
    is a rate, per second, whatever the control rate): s_i its load share, f_int,i the force of its
    internal wrench, idle whether the leader is idle (a release phase, :class:`ReleaseConfig`).
    The paper's followers score near zero on the first and third and low on the second. Leaders'
    rewards never include it: it leaves the leader's objective as it is (a leader's own, optional
    cost is :class:`LeaderRoleConfig`).

    Attributes:
        weight: the term's weight (0: off, the default; the multi-agent configs use 0.2).
        load: weight of the load-share error |s_i - 1|.
        internal: weight of the internal force over ``internal_scale``.
        rest: weight of the object's speed over ``rest_speed`` while the leader is idle.
        internal_scale: the force (N) that counts as one unit of squeeze (default 1 N).
        rest_speed: the speed (m/s) that counts as one unit while idle (default 0.05 m/s).
    """

    weight: float = 0.0
    load: float = 1.0
    internal: float = 1.0
    rest: float = 1.0
    internal_scale: float = 1.0
    rest_speed: float = 0.05

    _field: ClassVar[str] = "follower_role"
    _weights: ClassVar[tuple[str, ...]] = ("weight", "load", "internal", "rest")

    def cost(self, signals, i: int, idle: bool, dt: float) -> float:
        """The term follower ``i`` loses in one env step of ``dt`` s, from the team's
        :class:`~coopenv.team.roles.FollowerSignals` after it (see the class)."""
        rate = (self.load * abs(signals.load_share[i] - 1.0)
                + self._squeeze_and_rest(signals.internal_force[i], signals.object_speed, idle))
        return self.weight * dt * rate


@dataclass(frozen=True)
class LeaderRoleConfig(_RoleTerm):
    """A cost on a learned leader's reward in the ParallelEnv (off by default): the effort it
    spends, the squeeze it puts on the object, the force it still holds when it hands the object
    over and the motion it leaves when it goes idle.

    Per env step, a leader agent gets ``- weight * dt * (effort * |f_l| / leader_force_limit +
    internal * |f_int| / internal_scale + handover * last * |f_l| / handover_force + level *
    |(phi_o, theta_o)| / level_angle + rest * idle * |pdot_o| / rest_speed + spin * idle * |omega_o|
    / spin_rate)``, dt the control period: f_l the force it applied in the step (zero while held by
    ``leader_start_delay`` or idle), f_int the team's internal force (the norm of every robot's
    internal force stacked, the ``internal_force_N`` of ``info``), last whether the step is one of
    the task's final ``handover_seconds`` before its horizon, (phi_o, theta_o) the object's roll and
    pitch after the step (rad), omega_o its angular velocity, idle a release phase
    (:class:`ReleaseConfig`).

    Unlike the followers' role term this *changes the leader's objective*: the task's robustness
    alone rewards any push that reaches the target, and a leader that learns it pushes through the
    followers' damping (the whole-team run without it squeezed the slab with 23 N, eight times the
    paper's team, and left it moving at the horizon). The paper's PPC leader pays little of it (its
    funnels ask for a slow, settled approach: 0.055 of its force limit on reach, and a few
    hundredths of a newton sideways at the horizon), so a weight small beside the robustness keeps
    the task the leader's first goal. The handover part charges, in the steps it is spent, the force
    the leader still holds when it lets go (a learned leader held ~1 N at the horizon where PPC
    holds a few hundredths sideways); the leader sees the time to its segment's end, so it can plan
    for it. Measured on the whole team (the multi-agent record, docs/experiments): zeroing that force cut the slab's
    drift after the release only in part, and a team trained with the part on (2 over the last 4 s)
    still held ~1 N and drifted further, so the committed configs leave it off. The level part
    charges the object's roll and pitch at every step, the release's included: the reach formula
    constrains the position only, and a learned leader handed the slab over tilted 2-18 degrees
    where PPC keeps it level (off by default; trained with only beside the spin part, below). The
    rest and spin parts need release phases: the leader agent keeps acting (its wrench held at zero)
    through them, so the object's motion there is charged to what it did before the horizon. The
    spin part charges the turn the rest part misses: a learned leader yawed the slab 7-62 degrees on
    reach (the formula constrains the position only) and let go of it still turning at 1-9
    degrees/s, the bases circling at 15-114 mm/s while its centre moved at a few mm/s; the team
    coasted centimetres on that momentum (PPC lets go with the bases at 0.2-8 mm/s, the slab turned
    under 0.2 degrees). Measured: a team trained with it (and ``level``) on did not learn the task
    in 800k env steps and still turned the slab on its way, since only the release is charged
    (the multi-agent record, docs/experiments), so the committed configs leave it off.

    Attributes:
        weight: the term's weight (0: off, the default).
        effort: weight of the applied force over the leader's force limit.
        internal: weight of the team's internal force over ``internal_scale``.
        handover: weight of the applied force over ``handover_force`` in the last
            ``handover_seconds`` before the horizon (default 0: no handover part).
        level: weight of the object's tilt |(roll, pitch)| over ``level_angle`` (default 0: no
            level part).
        rest: weight of the object's speed over ``rest_speed`` while the leader is idle.
        spin: weight of the object's angular speed over ``spin_rate`` while the leader is idle
            (default 0: no spin part).
        internal_scale: the force (N) that counts as one unit of squeeze (default 10 N).
        handover_force: the force (N) that counts as one unit at the handover (default 1 N).
        handover_seconds: the handover window before the horizon, s (default 2 s).
        level_angle: the tilt (rad) that counts as one unit (default 0.1 rad, 5.7 degrees).
        rest_speed: the speed (m/s) that counts as one unit while idle (default 0.005 m/s).
        spin_rate: the angular speed (rad/s) that counts as one unit while idle (default 0.01
            rad/s: a grasp point 0.5 m from the centre then moves at ``rest_speed``).
    """

    weight: float = 0.0
    effort: float = 1.0
    internal: float = 1.0
    handover: float = 0.0
    rest: float = 1.0
    internal_scale: float = 10.0
    handover_force: float = 1.0
    handover_seconds: float = 2.0
    level: float = 0.0
    level_angle: float = 0.1
    rest_speed: float = 0.005
    spin: float = 0.0
    spin_rate: float = 0.01

    _field: ClassVar[str] = "leader_role"
    _weights: ClassVar[tuple[str, ...]] = ("weight", "effort", "internal", "handover", "level", "rest", "spin")

    def __post_init__(self):
        super().__post_init__()
        check_positive(f"{self._field}.handover_force", self.handover_force)
        check_non_negative(f"{self._field}.handover_seconds", self.handover_seconds)
        check_positive(f"{self._field}.level_angle", self.level_angle)
        check_positive(f"{self._field}.spin_rate", self.spin_rate)

    def cost(self, signals, force: float, force_limit: float, idle: bool, handing_over: bool, tilt: float,
             dt: float) -> float:
        """The term a leader loses in one env step of ``dt`` s: ``force`` the force it applied
        (N), ``force_limit`` its limit, ``handing_over`` whether the step is in the handover
        window, ``tilt`` the object's |(roll, pitch)| after the step (rad), ``signals`` the team's
        :class:`~coopenv.team.roles.FollowerSignals` after the step (see the class)."""
        rate = (self.effort * force / force_limit
                + (self.handover * force / self.handover_force if handing_over else 0.0)
                + self.level * tilt / self.level_angle
                + (self.spin * signals.object_spin / self.spin_rate if idle else 0.0)
                + self._squeeze_and_rest(signals.internal_force_total, signals.object_speed, idle))
        return self.weight * dt * rate


@dataclass(frozen=True)
class ReleaseConfig:
    """Release phases (off by default): with ``probability`` an episode runs on past the task's
    horizon for a window drawn uniformly from ``seconds`` during which the leader is idle (zero
    wrench, whoever drives it), so that followers learn what they are evaluated on: bringing the
    object to rest alone (Theorem 1). The STL reward is final by then; ``info["leader_idle"]``
    marks the window.

    Attributes:
        probability: the chance that an episode has a release phase (default 0).
        seconds: (low, high) of the window's length (default 5-20 s).
    """

    probability: float = 0.0
    seconds: tuple[float, float] = (5.0, 20.0)

    def __post_init__(self):
        check_number("release.probability", self.probability, low=0.0, high=1.0)
        lo, hi = self.seconds if isinstance(self.seconds, (tuple, list)) and len(self.seconds) == 2 else (None, None)
        if not (is_number(lo) and is_number(hi) and 0 < lo <= hi):
            raise ValueError(f"release.seconds must be (low, high) with 0 < low <= high, got {self.seconds!r}")
        object.__setattr__(self, "seconds", (float(lo), float(hi)))


def _nested(value, cls, name: str):
    """A nested config given as itself or as a mapping of its fields (YAML, RLlib env configs)."""
    if isinstance(value, cls):
        return value
    if isinstance(value, dict):
        return cls(**value)
    raise TypeError(f"{name} must be a {cls.__name__} or a mapping of its fields, got {type(value).__name__}")


@dataclass(frozen=True)
class EnvConfig:
    """What an environment simulates, how agents act and how they are rewarded.

    Attributes:
        task: a task family (``paper``, ``reach``, ``sequence``, ``lift``, ``avoid``, ``either``,
            ``until``, ``mix``, ``patrol``, ``slalom``, ``narrow``, ``dwell``) or an STL formula (default
            ``paper``).
            Families draw a new task at every reset from the reset seed; ``task_seed`` fixes it.
        task_seed: fixed seed of the family draw, or None (drawn per episode, below 10000).
        reward_mode: ``dense`` (telescoping robustness, the default), ``sparse``, ``windowed``, or
            the telescoping differences of another semantics, ``smooth`` (log-sum-exp) or
            ``cumulative`` (:mod:`coopenv.stl.semantics`).
        object_mass: slab mass in kg (default 0.05).
        n_followers, n_leaders: team size (default 2 and 1).
        object_size: the carried box (length, width, thickness; m; default the paper's 0.5 x 0.5 x
            0.02 m slab); object_com: its centre of mass's offset from the box's centre (m, default
            none); grasp_layout: ``"radial"``, ``"perimeter"`` or None (default: radial on the
            paper's slab, perimeter on any other box). :class:`coopenv.sim.SceneConfig` says what
            each means; a team too large for the object is refused at the first reset, naming the
            largest that fits.
        control_substeps: physics steps per environment step (default None: ``physics_hz / 20``, a
            20 Hz env step: 12 at 240 Hz, 6 at 120 Hz).
        physics_hz: the physics rate, one of :data:`PHYSICS_RATES` (default 240). 120 is the fast
            mode: half the physics steps per simulated second, the controllers at 120 Hz too,
            the env step still 50 ms; its fidelity against 240 Hz is measured in docs/speed.md
            (``python docs/fast_physics.py``). It sets ``world.time_step``, which must then be
            left at its default; ``world.solver_iterations`` left at None follows the rate
            (:data:`coopenv.sim.world.SOLVER_ITERATIONS`: 50 at 240 Hz, 60 at 120 Hz).
        follower_force_limit, follower_moment_limit: the wrench an action of 1 means for a follower
            (default 16 N, 2 N m).
        leader_force_limit, leader_moment_limit: likewise for a leader (default 64 N, 8 N m: above
            the PPC baseline's own 60 N, 6 N m, so the baseline is never clipped). Powers of two
            make wrench / limit * limit exact, so a baseline run through an env reproduces the
            direct run bit for bit.
        margin: robustness margin of the leader's funnels compiled from the task (default 0.02 m).
        paper_funnels: for the ``paper`` task, give the leader the paper's hand-made funnels (default
            True, as the script).
        world, actuation: physics and actuation settings.
        randomization: domain randomisation (default none).
        termination: when an episode has failed (:class:`~coopenv.team.TerminationConfig`).
        failure_penalty: subtracted from the reward of a step that ends the episode by a failure
            (drop, broken grasp, singularity, physics), default 1.0. Without it a learner could
            lock in a good held robustness by breaking the grasp.
        target_potential: w (per metre), or 0 (default, off): adds the potential-based shaping
            gamma psi(s') - psi(s), psi = -w |p_o - active funnel target| (0 at the episode's end),
            to the reward. It keeps the maximiser of the undiscounted return (the formula's
            robustness) with ``potential_discount=1``, and of the learner's discounted return when
            it is the learner's discount (:mod:`coopenv.stl.shaping`). Needs a task with a sound
            plan: the paper's fragment, or the extended compiler's (:mod:`coopenv.stl.planning`:
            the active target is then its active via-point, round obstacles and along corridors).
            The plan shapes the reward only; no observation shows it.
        potential_discount: that gamma (default 0.99), for this shaping and the next.
        conjunct_potential: w, or 0 (default, off): the shaping gamma psi(s') - psi(s) with psi =
            w times the sum of the top-level conjuncts' held robustness (each clipped to the
            observation's robustness clip), for any formula: each conjunct's loss (an obstacle
            entered, a corridor left) is felt at the step that causes it, where the robustness's
            min hides it behind the unreached target. psi is kept at the end, so with
            ``potential_discount=1`` the return is the robustness plus w times the sum of the
            conjuncts' final robustness, less a start value
            (:class:`~coopenv.stl.shaping.ConjunctPotential` says why).
        follower_law: the followers' weight estimate: ``band`` (default, ours: (13) projected onto
            a band around its settled value, :class:`~coopenv.control.FollowerConfig`: the
            estimate converges to m_o / N_f and the leader can lift and lower the object),
            ``band_v02`` (the band of release 0.2, :meth:`~coopenv.control.FollowerConfig.band_v02`:
            lift-and-hold cycles walk its centre away, a push from the start is learned as weight;
            the v0 ids of the paper task and lift keep it), ``projected`` ((13) projected onto the
            fixed [0, 0.1] kg of earlier releases) or ``paper`` ((13) as written: a stiff vertical
            spring that holds the start height). The reach and sequence variants use ``paper``:
            their tasks keep one height, and their benchmarks (and learned leaders) are defined on
            the paper's model. A ``follower_config`` given to the env overrides this.
        follower_action: what a follower agent's action means in the ParallelEnv. ``residual``
            (default): a wrench added to the paper's law (12)-(14), which runs inside the env at
            every physics step, so the zero action is the paper's follower at 240 Hz.
            ``damping``: a variable impedance on the same law: action a scales the damping K_v of
            (14) entry by entry to K_v * damping_range ** a (the zero action is the paper's
            follower, bit for bit). A positive damping cannot put energy into the object, so
            whatever the policy does the followers stay passive and bring the object to rest when
            the leader stops (Theorem 1's argument with K_v(t) >= K_v / damping_range); the
            weight is the law's estimate. A residual cannot promise that: any horizontal residual
            the policy leaves at rest keeps pushing the object (0.2 N a follower moves the slab
            at 1.4 cm/s after 4 s, still gaining), so its bias must vanish to the milli-newton.
            ``wrench``: the raw end-effector wrench, held for ``control_substeps`` steps.
        leader_action: what a leader agent's action means in the ParallelEnv. ``wrench``
            (default): the end-effector wrench [force; moment], 6 entries over
            ``leader_force_limit`` / ``leader_moment_limit``. ``force``: the force alone, 3
            entries over ``leader_force_limit``, the moment held at zero: a leader that can push
            the object but not turn it. Whatever orientation the task leaves free, the followers'
            compliance (14) alone decides it (the paper's PPC leader (22) holds the start
            orientation with its moment; its force part is what ``force`` leaves a learner). A
            PPC leader run inside (``baseline_roles``) keeps its wrench. The Gymnasium env refuses
            ``force``.
        residual_force_limit, residual_moment_limit: the residual an action of 1 means (default
            4 N, 0.5 N m: several times the law's own wrench on the default slab).
        damping_range: the factor an action of +-1 scales the damping by under ``damping``
            actions (default 4: K_v in [K_v / 4, 4 K_v]; the angular part stays below the
            K_v dt / I ~ 2 at which the 240 Hz law oscillates, :class:`FollowerConfig`; at
            ``physics_hz=120`` the step doubles, so keep it at 3 or less there).
        baseline_roles: roles (``"follower"``, ``"leader"``) that the paper's controllers drive
            inside the ParallelEnv at every physics step; their robots are not agents. Default
            () (every robot an agent). ``"leader"`` needs one leader and a task in the paper's
            fragment. The Gymnasium env always runs its followers' law inside and refuses ``"leader"``.
        predicate_features: rows of the formula-generic task block appended to the Gymnasium env's
            observation (default 0: none; 12 for the avoid, either, until and mix variants): for
            each predicate of the task its margin, gradient, window and role
            (:mod:`coopenv.stl.features`), so that one policy architecture serves any formula. A
            task with more predicate occurrences is refused at reset. The ParallelEnv refuses it.
        follower_role: the role term of the followers' rewards in the ParallelEnv
            (:class:`FollowerRoleConfig`, or a mapping of its fields; default off).
        leader_role: the cost of the leader agents' rewards in the ParallelEnv: effort, squeeze,
            motion left at the horizon (:class:`LeaderRoleConfig`, or a mapping; default off). It
            changes a learned leader's objective, so it is off unless asked for; the Gymnasium env's
            and the inside PPC leader's rewards never include it.
        release: release phases after the task's horizon, the leader idle
            (:class:`ReleaseConfig`, or a mapping; default off). The ParallelEnv's: the Gymnasium env
            refuses them.
        leader_start_delay: seconds from the episode's start during which leader *agents'*
            wrenches are checked and held at zero (default 0: none), as the PPC leader's own
            :attr:`~coopenv.control.LeaderConfig.start_delay` (0.6 s) does: the followers learn
            the weight on an object at rest (:attr:`~coopenv.control.FollowerConfig.learning_time`),
            and a leader that pushes meanwhile is taken into their estimate for the whole episode.
            The ParallelEnv's (a PPC leader inside keeps its own delay); the Gymnasium env refuses it.
        perturbation: forces on the object from outside, an unknown payload, floor friction, sensor
            noise and delays (:class:`~coopenv.team.perturbation.PerturbationConfig`, or a mapping of
            its fields; default none, the unperturbed episode bit for bit). Drawn from a generator
            spawned off the reset seed's: a seed's task and start are those of its unperturbed
            episode. Its ``mass_range`` and ``randomization.mass_range`` are one draw: give one.
        observation_dtype: ``"float64"`` (default: the simulation's own numbers) or ``"float32"``:
            the observation spaces', observations' and ``state()``'s dtype, for learners whose
            networks take float32 (BenchMARL, TorchRL); the episode is the same, only cast.
    """

    task: str = "paper"
    task_seed: int | None = None
    reward_mode: str = "dense"
    object_mass: float = 0.05
    n_followers: int = 2
    n_leaders: int = 1
    object_size: tuple[float, float, float] = PAPER_OBJECT_SIZE
    object_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    grasp_layout: str | None = None
    control_substeps: int | None = None
    physics_hz: int = 240
    follower_force_limit: float = 16.0
    follower_moment_limit: float = 2.0
    leader_force_limit: float = 64.0
    leader_moment_limit: float = 8.0
    margin: float = 0.02
    paper_funnels: bool = True
    world: WorldConfig = field(default_factory=WorldConfig)
    actuation: ActuationConfig = field(default_factory=ActuationConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)
    failure_penalty: float = 1.0
    target_potential: float = 0.0
    potential_discount: float = 0.99
    conjunct_potential: float = 0.0
    follower_law: str = "band"
    follower_action: str = "residual"
    leader_action: str = "wrench"
    residual_force_limit: float = 4.0
    residual_moment_limit: float = 0.5
    damping_range: float = 4.0
    baseline_roles: tuple[str, ...] = ()
    predicate_features: int = 0
    follower_role: FollowerRoleConfig = field(default_factory=FollowerRoleConfig)
    leader_role: LeaderRoleConfig = field(default_factory=LeaderRoleConfig)
    release: ReleaseConfig = field(default_factory=ReleaseConfig)
    leader_start_delay: float = 0.0
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)
    observation_dtype: str = "float64"

    def __post_init__(self):
        object.__setattr__(self, "perturbation", _nested(self.perturbation, PerturbationConfig, "perturbation"))
        object.__setattr__(self, "follower_role", _nested(self.follower_role, FollowerRoleConfig, "follower_role"))
        object.__setattr__(self, "leader_role", _nested(self.leader_role, LeaderRoleConfig, "leader_role"))
        object.__setattr__(self, "release", _nested(self.release, ReleaseConfig, "release"))
        check_non_negative("target_potential", self.target_potential)
        check_non_negative("conjunct_potential", self.conjunct_potential)
        check_number("potential_discount", self.potential_discount, low=0.0, high=1.0, low_open=True)
        if self.follower_law not in FOLLOWER_LAWS:
            raise ValueError(f"follower_law must be one of {FOLLOWER_LAWS}, got {self.follower_law!r}")
        if self.follower_action not in FOLLOWER_ACTIONS:
            raise ValueError(f"follower_action must be one of {FOLLOWER_ACTIONS}, got {self.follower_action!r}")
        if self.leader_action not in LEADER_ACTIONS:
            raise ValueError(f"leader_action must be one of {LEADER_ACTIONS}, got {self.leader_action!r}")
        check_number("damping_range", self.damping_range, low=1.0)
        check_non_negative("leader_start_delay", self.leader_start_delay)
        if self.observation_dtype not in OBSERVATION_DTYPES:
            raise ValueError(f"observation_dtype must be one of {OBSERVATION_DTYPES}, got {self.observation_dtype!r}")
        roles = self.baseline_roles
        if isinstance(roles, str) or not all(r in ROLES for r in roles):
            raise ValueError(f"baseline_roles must be a tuple of roles from {ROLES}, got {roles!r}")
        object.__setattr__(self, "baseline_roles", tuple(dict.fromkeys(roles)))
        check_non_negative("failure_penalty", self.failure_penalty)
        if not isinstance(self.task, str):
            raise TypeError(f"task must be a str (family name or formula), got {type(self.task).__name__}")
        if self.reward_mode not in REWARD_MODES:
            raise ValueError(f"reward_mode must be one of {REWARD_MODES}, got {self.reward_mode!r}")
        check_int("physics_hz", self.physics_hz)
        check_int("predicate_features", self.predicate_features, low=0)
        if self.physics_hz not in PHYSICS_RATES:
            raise ValueError(f"physics_hz must be one of {PHYSICS_RATES}, got {self.physics_hz!r}")
        if abs(self.world.time_step * self.physics_hz - 1.0) > 1e-9:
            if abs(self.world.time_step - WorldConfig().time_step) > 1e-12:
                raise ValueError(f"world.time_step {self.world.time_step!r} disagrees with physics_hz "
                                 f"{self.physics_hz!r}: set physics_hz and leave world.time_step at its default")
            object.__setattr__(self, "world", replace(self.world, time_step=1.0 / self.physics_hz))
        if self.control_substeps is None:
            object.__setattr__(self, "control_substeps", self.physics_hz // CONTROL_HZ)
        check_int("control_substeps", self.control_substeps, low=1)
        for name in (
            "follower_force_limit",
            "follower_moment_limit",
            "leader_force_limit",
            "leader_moment_limit",
            "object_mass",
            "residual_force_limit",
            "residual_moment_limit",
        ):
            check_positive(name, getattr(self, name))
        for name in ("n_followers", "n_leaders"):
            check_int(name, getattr(self, name), low=0)
        if self.n_followers + self.n_leaders < 2:
            raise ValueError("an environment needs at least two robots")
        for name in ("object_size", "object_com"):  # lists from YAML or JSON configs
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        scene = self.scene_config()  # the object and layout checked here, where they enter
        if scene.layout == "perimeter" and self.randomization.grasp_radius_noise >= scene.grasp_inset:
            raise ValueError(f"randomization.grasp_radius_noise {self.randomization.grasp_radius_noise!r} would put "
                             f"grasps off the object: below the perimeter layout's inset {scene.grasp_inset!r} m")
        if self.n_followers > 0:
            size = self.object_size
            check_payload(self.object_mass, self.n_followers, "object_mass", size)
            if self.randomization.mass_range is not None:
                check_payload(self.randomization.mass_range[1], self.n_followers, "randomization.mass_range", size)
            self.perturbation.check_payload(self.n_followers, size)
        if self.perturbation.mass_range is not None and self.randomization.mass_range is not None:
            raise ValueError(f"perturbation.mass_range {self.perturbation.mass_range!r} and randomization.mass_range "
                             f"{self.randomization.mass_range!r}: both draw the object's mass, give one")
        if self.task_seed is not None and (not isinstance(self.task_seed, int) or isinstance(self.task_seed, bool)):
            raise TypeError(f"task_seed must be an int or None, got {self.task_seed!r}")

    def scene_config(self, **start) -> SceneConfig:
        """The scene of this config's team, object and layout; ``start`` the episode's draws
        (``object_mass``, ``object_pose``, ``grasp_radius``, ``grasp_inset``)."""
        fields = dict(n_followers=self.n_followers, n_leaders=self.n_leaders, object_mass=self.object_mass,
                      object_size=self.object_size, object_com=self.object_com, grasp_layout=self.grasp_layout)
        return SceneConfig(**{**fields, **start})

    def follower_config(self) -> FollowerConfig:
        """The FollowerConfig of ``follower_law`` (the default gains)."""
        if self.follower_law == "band":
            return FollowerConfig()
        if self.follower_law == "band_v02":
            return FollowerConfig.band_v02()
        return FollowerConfig.fixed_projection() if self.follower_law == "projected" else FollowerConfig.paper_law()

    @property
    def control_dt(self) -> float:
        return self.control_substeps * self.world.time_step

    @property
    def follower_limits(self) -> tuple[float, ...]:
        """What an action of 1 means for each entry of a follower's wrench (N, N, N, N m, N m, N m)."""
        return (self.follower_force_limit,) * 3 + (self.follower_moment_limit,) * 3

    @property
    def leader_limits(self) -> tuple[float, ...]:
        """What an action of 1 means for each entry of a leader's wrench (N, N, N, N m, N m, N m)."""
        return (self.leader_force_limit,) * 3 + (self.leader_moment_limit,) * 3
