"""Scene builder: N mobile manipulators rigidly grasping one slab (the paper's Fig. 2).

The robots stand evenly around the object. Each one's initial configuration is solved so that its
end-effector sits exactly at its grasp pose with the object at x_o(0); then the grasps are closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from ..spatial import rpy_to_matrix, rpy_to_quat
from ..validation import check_int, check_positive
from .assets import OBJECT_URDF, ROBOT_URDF, urdf_path
from .grasp import Grasp
from .kinematics import team_kinematics
from .objects import GRASP_LAYOUTS, PAPER_OBJECT_SIZE, object_urdf, perimeter_arcs, perimeter_grasps, radial_grasps
from .payload import Payload
from .robot import Robot, RobotState
from .world import World, WorldConfig

__all__ = ["SceneConfig", "Scene", "TeamState", "build_scene", "largest_team", "team_fits", "DEFAULT_ARM_POSTURE"]

#: Arm posture (candle zero) the initial configuration is solved near: shoulder leaning back,
#: elbow forward, wrist horizontal, gripper rolled so the fingers close vertically on the slab
#: edge. Near this pose the grasp point is 0.40 m above the floor and ~0.5 m ahead of the base.
DEFAULT_ARM_POSTURE = (0.0, -0.3, 1.8, math.pi / 2 - 1.5, math.pi / 2)


@dataclass(frozen=True)
class SceneConfig:
    """What the scene holds and where it starts.

    Attributes:
        n_followers: follower robots (default 2, as in the paper).
        n_leaders: leader robots (default 1). At least two robots in all.
        object_mass: slab mass in kg (default 0.05, the paper's).
        object_pose: x_o(0) = [p, eta] (default [0, 0, 0.4, 0, 0, 0]) of the object's frame, its
            centre of mass.
        object_size: the object's box (length x, width y, thickness z; m; default the paper's
            0.5 x 0.5 x 0.02 m slab, :data:`~coopenv.sim.objects.PAPER_OBJECT_SIZE`).
        object_com: the centre of mass's offset from the box's geometric centre (m, object frame;
            default none). The grasps stay where the box's edges are.
        grasp_layout: ``"radial"`` or ``"perimeter"`` (:mod:`coopenv.sim.objects`); default None:
            radial on the paper's slab, perimeter on any other box.
        grasp_radius: distance of each grasp point from the box's centre, in its plane, in the
            radial layout (default 0.22 m: 3 cm in from the edge of the 0.5 m slab).
        grasp_inset: distance of each grasp point in from its edge in the perimeter layout
            (default 0.03 m, as the paper's radial grasps are).
        robot_angles: bearing of each robot's grasp point around the slab (rad, object frame),
            followers first, in the radial layout; default :meth:`angles`.
        robot_urdf, object_urdf: model files (default the bundled urdf/youbot.urdf; the object's
            the bundled urdf/slab.urdf for the paper's slab, else a box generated from
            ``object_size`` and ``object_com``, :func:`~coopenv.sim.objects.object_urdf`).
        arm_posture: arm joint values the initial configuration is solved near.
        grasp_max_force: force limit of each grasp constraint in N (default 1e4).
        ik_tolerance: residual (m and rad) the initial configuration must reach (default 1e-5).
    """

    n_followers: int = 2
    n_leaders: int = 1
    object_mass: float = 0.05
    object_pose: tuple[float, ...] = (0.0, 0.0, 0.4, 0.0, 0.0, 0.0)
    object_size: tuple[float, float, float] = PAPER_OBJECT_SIZE
    object_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    grasp_layout: str | None = None
    grasp_radius: float = 0.22
    grasp_inset: float = 0.03
    robot_angles: tuple[float, ...] | None = None
    robot_urdf: str | None = None
    object_urdf: str | None = None
    arm_posture: tuple[float, ...] = DEFAULT_ARM_POSTURE
    grasp_max_force: float = 1.0e4
    ik_tolerance: float = 1.0e-5

    def __post_init__(self) -> None:
        for name in ("n_followers", "n_leaders"):
            check_int(name, getattr(self, name), low=0)
        if self.n_robots < 2:
            raise ValueError(
                f"a cooperative scene needs at least two robots, got n_followers={self.n_followers}, "
                f"n_leaders={self.n_leaders}"
            )
        check_positive("object_mass", self.object_mass)
        pose = np.asarray(self.object_pose, dtype=float)
        if pose.shape != (6,) or not np.all(np.isfinite(pose)):
            raise ValueError(f"object_pose must be 6 finite numbers [p, eta], got {self.object_pose!r}")
        if abs(math.cos(pose[4])) < 0.1:
            raise ValueError(f"object_pose: pitch {pose[4]!r} is too close to the Euler singularity")
        check_positive("grasp_radius", self.grasp_radius)
        check_positive("grasp_inset", self.grasp_inset)
        size = np.asarray(self.object_size, dtype=float)
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise ValueError(f"object_size must be 3 positive lengths (x, y, z in m), got {self.object_size!r}")
        com = np.asarray(self.object_com, dtype=float)
        if com.shape != (3,) or not np.all(np.isfinite(com)) or np.any(np.abs(com) >= size / 2):
            raise ValueError(f"object_com must be 3 numbers inside the box (|offset| below half of object_size "
                             f"{list(self.object_size)}), got {self.object_com!r}")
        if self.grasp_layout is not None and self.grasp_layout not in GRASP_LAYOUTS:
            raise ValueError(f"grasp_layout must be one of {GRASP_LAYOUTS} or None, got {self.grasp_layout!r}")
        if self.layout == "perimeter":
            if self.grasp_inset >= min(size[0], size[1]) / 2:
                raise ValueError(f"grasp_inset {self.grasp_inset!r} leaves no edge on the {self.object_size_text} "
                                 "object: it must be below half its smaller side")
            if self.robot_angles is not None:
                raise ValueError("robot_angles: the perimeter layout places the grasps along the edges; give "
                                 "grasp_layout='radial' to place them by bearing")
        if self.robot_angles is not None and len(self.robot_angles) != self.n_robots:
            raise ValueError(
                f"robot_angles must give one angle per robot ({self.n_robots}), got {len(self.robot_angles)}"
            )
        for name in ("robot_urdf", "object_urdf"):
            v = getattr(self, name)
            if v is not None and not Path(v).is_file():
                raise ValueError(f"{name}: no URDF at {str(v)!r}")

        if self.layout == "radial":
            points, _ = radial_grasps(self.angles(), self.grasp_radius)
            outside = np.any(np.abs(points) > size[:2] / 2, axis=1)
            if np.any(outside):
                robot = self.agent_names[int(np.argmax(outside))]
                raise ValueError(f"grasp_radius {self.grasp_radius!r}: robot {robot!r}'s radial grasp lies outside "
                                 f"the {self.object_size_text} object")

    @property
    def n_robots(self) -> int:
        return self.n_followers + self.n_leaders

    @property
    def is_paper_object(self) -> bool:
        """Whether the object is the paper's slab: its size, no offset centre of mass."""
        return tuple(float(v) for v in self.object_size) == PAPER_OBJECT_SIZE and not any(self.object_com)

    @property
    def layout(self) -> str:
        """The grasp layout in force (``grasp_layout``, or its default for this object)."""
        if self.grasp_layout is not None:
            return self.grasp_layout
        return "radial" if tuple(float(v) for v in self.object_size) == PAPER_OBJECT_SIZE else "perimeter"

    @property
    def object_size_text(self) -> str:
        return "x".join(f"{float(v):g}" for v in self.object_size) + " m"

    def object_file(self) -> Path:
        """The object's URDF: ``object_urdf``, the bundled slab, or this box generated."""
        if self.object_urdf:
            return Path(self.object_urdf)
        if self.is_paper_object:
            return urdf_path(OBJECT_URDF)
        return object_urdf(self.object_size, self.object_com)

    def grasp_points(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points, normals)``: each robot's grasp point (N, 3) in the object frame (its centre of
        mass) and the outward unit normal (N, 2, in the object's plane) it is approached against,
        followers first, in :attr:`layout`."""
        if self.layout == "radial":
            points, normals = radial_grasps(self.angles(), self.grasp_radius)
        else:
            points, normals = perimeter_grasps(self.object_size, self.grasp_inset, self.n_followers, self.n_leaders)
        com = np.asarray(self.object_com, dtype=float)
        return np.column_stack((points, np.zeros(len(points)))) - com, normals

    @property
    def agent_names(self) -> list[str]:
        return [f"follower_{i}" for i in range(self.n_followers)] + [f"leader_{i}" for i in range(self.n_leaders)]

    def angles(self) -> np.ndarray:
        """Bearing of each robot's grasp point, followers first.

        By default the followers stand evenly around the slab, so that equal lifting forces at
        their grasps put no moment on it (the grasp points' centroid is the centre of mass), and
        the leaders stand in the gaps between them. With fewer than two followers, or more leaders
        than gaps, all robots are spaced evenly.
        """
        if self.robot_angles is not None:
            return np.asarray(self.robot_angles, dtype=float)
        return perimeter_arcs(self.n_followers, self.n_leaders, 2.0 * np.pi)


@dataclass
class TeamState:
    """Every robot's state in one array per quantity, robots along the first axis (followers
    first). Each robot's :class:`RobotState` holds views of row i, so both stay in step.

    q, qd: (N, n); ee_pos: (N, 3); ee_rot: (N, 3, 3); ee_twist: (N, 6); jacobian: (N, 6, n);
    gravity: (N, n).
    """

    q: np.ndarray
    qd: np.ndarray
    ee_pos: np.ndarray
    ee_rot: np.ndarray
    ee_twist: np.ndarray
    jacobian: np.ndarray
    gravity: np.ndarray

    @classmethod
    def zeros(cls, n_robots: int, n: int) -> TeamState:
        return cls(
            np.zeros((n_robots, n)), np.zeros((n_robots, n)), np.zeros((n_robots, 3)),
            np.tile(np.eye(3), (n_robots, 1, 1)), np.zeros((n_robots, 6)), np.zeros((n_robots, 6, n)),
            np.zeros((n_robots, n)),
        )

    def row(self, i: int) -> RobotState:
        return RobotState(self.q[i], self.qd[i], self.ee_pos[i], self.ee_rot[i], self.ee_twist[i],
                          self.jacobian[i], self.gravity[i])


@dataclass
class Scene:
    """A built scene: the world, the payload, the robots (followers first), their grasps.

    ``team`` holds every robot's state in shared arrays (see :class:`TeamState`); all robots are
    built from one URDF, so one :class:`~coopenv.sim.kinematics.ChainModel` serves them all.
    """

    world: World
    config: SceneConfig
    payload: Payload
    robots: list[Robot]
    grasps: list[Grasp]
    team: TeamState | None = None

    def __post_init__(self):
        if self.team is None:
            self.team = TeamState.zeros(len(self.robots), self.robots[0].n)
            for i, robot in enumerate(self.robots):
                robot.bind_state(self.team.row(i))
        self.model = self.robots[0].model
        self._work = np.zeros((len(self.model.kinds), 9))
        self._joint_reads = [(r.body_id, r.joint_indices) for r in self.robots]

    @property
    def names(self) -> list[str]:
        return self.config.agent_names

    @property
    def followers(self) -> list[Robot]:
        return self.robots[: self.config.n_followers]

    @property
    def leaders(self) -> list[Robot]:
        return self.robots[self.config.n_followers :]

    def update(self) -> None:
        """Refresh every robot's and the payload's state: one getJointStates per robot, then the
        whole team's kinematics in one compiled call."""
        cid = self.world.client_id
        team = self.team
        for i, (body, joints) in enumerate(self._joint_reads):
            js = pb.getJointStates(body, joints, physicsClientId=cid)
            team.q[i] = [s[0] for s in js]
            team.qd[i] = [s[1] for s in js]
        m = self.model
        team_kinematics(m.origins, m.kinds, m.q_index, m.table, self.world.config.gravity, team.q, team.qd,
                        team.ee_pos, team.ee_rot, team.jacobian, team.gravity, team.ee_twist, self._work)
        self.payload.update()

    def can_rearrange(self, config: SceneConfig) -> bool:
        """Whether :meth:`rearrange` can put this scene's bodies into ``config``'s starting state:
        the same team (followers, leaders) built from the same model files, every grasp still
        attached."""
        c = self.config
        same_team = (config.n_followers, config.n_leaders, config.robot_urdf, config.object_file()) == (
            c.n_followers, c.n_leaders, c.robot_urdf, c.object_file())
        return same_team and all(g.attached for g in self.grasps)

    def rearrange(self, config: SceneConfig) -> None:
        """Put the bodies already loaded into the starting state :func:`build_scene` gives for
        ``config`` (the object's pose and mass, the grasp radius and layout, the robots' solved
        configurations at rest, the grasps' offsets), without reconnecting or reloading a model:
        ~1/7 of a build. The physics from here is the new build's, bit for bit (tested): every
        joint and the object are set at rest, the grasp constraints are moved rather than
        recreated, so the solver meets its constraints in the same order, and the engine keeps no
        warm-start data for them.

        Raises ValueError for a config of another team or model files, or after a grasp was
        removed (:meth:`can_rearrange`), or, as :func:`build_scene` does, when an arm cannot reach
        its grasp; after that last error the scene is half placed and should be closed."""
        if not self.can_rearrange(config):
            c = self.config
            raise ValueError(
                f"rearrange: this scene holds n_followers={c.n_followers}, n_leaders={c.n_leaders} "
                f"(robot_urdf={c.robot_urdf!r}, object_urdf={c.object_urdf!r}, "
                f"{sum(g.attached for g in self.grasps)} of {len(self.grasps)} grasps attached), the config "
                f"asks for n_followers={config.n_followers}, n_leaders={config.n_leaders} "
                f"(robot_urdf={config.robot_urdf!r}, object_urdf={config.object_urdf!r}): build a new scene"
            )
        if len(config.arm_posture) != self.robots[0].n_arm:
            raise ValueError(f"arm_posture must have {self.robots[0].n_arm} values, got {len(config.arm_posture)}")
        pose = np.asarray(config.object_pose, dtype=float)
        self.payload.set_mass(config.object_mass)
        self.payload.place(pose[:3], rpy_to_quat(pose[3:]))
        for robot, grasp, point, normal in zip(self.robots, self.grasps, *config.grasp_points()):
            offset_p, offset_q = _place_robot(config, robot, point, normal)
            grasp.move(offset_p, offset_q, max_force=config.grasp_max_force)
        _check_no_overlap(config, self.robots, self.world.config)
        self.config = config
        self.world.step_count = 0
        self.update()

    def close(self) -> None:
        self.world.close()


def _ee_target(g_local: np.ndarray, normal: np.ndarray, p_o: np.ndarray, R_o: np.ndarray):
    """Grasp point and end-effector rotation, in the object frame and in the world, of the grasp
    at ``g_local`` (object frame) approached against the outward ``normal`` (in the object's plane)."""
    c, s = float(normal[0]), float(normal[1])
    z_axis = -np.array([c, s, 0.0])  # approach: into the object, across its edge
    y_axis = np.array([0.0, 0.0, 1.0])  # fingers close across the slab's thickness
    x_axis = np.cross(y_axis, z_axis)
    R_local = np.column_stack((x_axis, y_axis, z_axis))
    return g_local, R_local, p_o + R_o @ g_local, R_o @ R_local


def solve_configuration(robot: Robot, p_des, R_des, q_start, q_nominal=None, tol: float = 1e-6,
                        max_iter: int = 300, joints: slice | None = None):
    """Damped least-squares IK for the end-effector pose (p_des, R_des) from ``q_start``, over
    ``joints`` (default all: base and arm), with a posture bias toward ``q_nominal`` in the null
    space if given. Returns (q, the largest residual in m and rad)."""
    sel = slice(None) if joints is None else joints
    q = q_start.copy()
    lo = np.where(np.isfinite(robot.lower_limits), robot.lower_limits, -1e9)[sel]
    hi = np.where(np.isfinite(robot.upper_limits), robot.upper_limits, 1e9)[sel]
    lam2 = 1e-6
    err = np.inf
    for _ in range(max_iter):
        robot.reset_joints(q)
        st = robot.state
        e = np.concatenate((p_des - st.ee_pos, Rotation.from_matrix(R_des @ st.ee_rot.T).as_rotvec()))
        err = float(np.max(np.abs(e)))
        if err < tol:
            break
        J = st.jacobian[:, sel]
        JJt = J @ J.T + lam2 * np.eye(6)
        dq = J.T @ np.linalg.solve(JJt, e)
        if q_nominal is not None:
            bias = 0.2 * (q_nominal[sel] - q[sel])
            dq += bias - J.T @ np.linalg.solve(JJt, J @ bias)
        q[sel] = np.clip(q[sel] + dq, lo, hi)
    return q, err


def _first_overlap(robots: list[Robot]):
    """(name, name, depth in m) of the first two robots whose bodies interpenetrate, or None."""
    for i, a in enumerate(robots):
        cid = a.world.client_id
        for b in robots[i + 1 :]:
            points = pb.getClosestPoints(a.body_id, b.body_id, 0.0, physicsClientId=cid)
            depth = -min((p[8] for p in points), default=0.0)
            if depth > 1e-4:
                return a.name, b.name, depth
    return None


def grasp_text(config: SceneConfig) -> str:
    """The object and its grasp layout in words, for messages."""
    where = (f"radial grasps at {config.grasp_radius:g} m" if config.layout == "radial"
             else f"grasps {config.grasp_inset:g} m in from the edges")
    return f"the {config.object_size_text} object, {where}"


def team_fits(config: SceneConfig, world_config: WorldConfig | None = None) -> bool:
    """Whether the team of ``config`` builds: every arm reaches its grasp, no two robots overlap."""
    try:
        build_scene(config, world_config).close()
    except ValueError:
        return False
    return True


def largest_team(config: SceneConfig, world_config: WorldConfig | None = None, limit: int = 16) -> int:
    """The most followers (with ``config``'s leaders, object and layout) that fit around the object:
    the team grown one follower at a time from the smallest until one no longer builds (robots
    overlapping or a grasp out of reach; at most ``limit``). 0 when no team with these leaders fits."""
    from dataclasses import replace

    check_int("limit", limit, low=1)
    fits = 0
    for n_followers in range(max(0, 2 - config.n_leaders), limit + 1):
        if not team_fits(replace(config, n_followers=n_followers, robot_angles=None), world_config):
            break
        fits = n_followers
    return fits


def _largest_team_hint(config: SceneConfig, world_config: WorldConfig | None) -> str:
    """Which smaller team of this object and layout fits (fewer followers, the same leaders)."""
    from dataclasses import replace

    for n_followers in range(config.n_followers - 1, -1, -1):
        if n_followers + config.n_leaders < 2:
            break
        trial = replace(config, n_followers=n_followers, robot_angles=None)
        if not team_fits(trial, world_config):
            continue
        room = "a larger grasp_radius" if config.layout == "radial" else "a larger object"
        return (
            f"The largest team that fits is {trial.n_robots} robots "
            f"(n_followers={n_followers}, n_leaders={config.n_leaders}); {room} leaves more room."
        )
    return "No smaller team with these leaders fits either."


def _place_robot(config: SceneConfig, robot: Robot, point: np.ndarray,
                 normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve the robot's configuration so that its end-effector sits at its grasp (at ``point``,
    approached against ``normal``: :meth:`SceneConfig.grasp_points`) of the object at
    ``config.object_pose`` and teleport it there (velocities zero).
    Returns the grasp's offset (position, quaternion) in the object frame. Raises ValueError
    when the arm cannot reach the grasp pose."""
    pose = np.asarray(config.object_pose, dtype=float)
    p_o, R_o = pose[:3], rpy_to_matrix(pose[3:])
    arm = np.asarray(config.arm_posture, dtype=float)
    robot.reset_joints(np.concatenate((np.zeros(robot.n_base), arm)))
    ee_in_base = robot.state.ee_pos.copy()
    g_local, R_local, p_des, R_des = _ee_target(point, normal, p_o, R_o)
    yaw = math.atan2(R_des[1, 2], R_des[0, 2])
    c, s = math.cos(yaw), math.sin(yaw)
    ex, ey = ee_in_base[0], ee_in_base[1]
    base_xy = p_des[:2] - np.array([c * ex - s * ey, s * ex + c * ey])
    q_nominal = np.concatenate(([base_xy[0], base_xy[1], yaw], arm))
    q, err = solve_configuration(robot, p_des, R_des, q_nominal, q_nominal, config.ik_tolerance)
    if err > config.ik_tolerance:
        raise ValueError(
            f"scene: robot {robot.name!r} cannot reach its grasp pose at {np.round(p_des, 3).tolist()} "
            f"(residual {err:.3g} after IK; object_pose={list(config.object_pose)}, {grasp_text(config)})"
        )
    robot.reset_joints(q)
    st = robot.state
    offset_q = Rotation.from_matrix(R_o.T @ st.ee_rot).as_quat()
    offset_p = R_o.T @ (st.ee_pos - p_o)
    return offset_p, offset_q


def _check_no_overlap(config: SceneConfig, robots: list[Robot], world_config: WorldConfig | None) -> None:
    clash = _first_overlap(robots)
    if clash is not None:
        a, b, depth = clash
        raise ValueError(
            f"scene: robots {a!r} and {b!r} overlap by {depth * 100:.1f} cm at their grasps "
            f"(n_followers={config.n_followers}, n_leaders={config.n_leaders}, {grasp_text(config)}): "
            f"their grasps would tear at the first step. "
            f"{_largest_team_hint(config, world_config)}"
        )


def build_scene(config: SceneConfig | None = None, world_config: WorldConfig | None = None) -> Scene:
    """Build the grasped scene. Raises ValueError when an arm cannot reach its grasp pose, or when
    two robots interpenetrate at their grasps (too many robots around the object)."""
    config = config if config is not None else SceneConfig()
    robot_file = Path(config.robot_urdf) if config.robot_urdf else urdf_path(ROBOT_URDF)
    object_file = config.object_file()
    if not robot_file.is_file():
        raise ValueError(f"robot_urdf: no URDF at {str(robot_file)!r}")
    if not object_file.is_file():
        raise ValueError(f"object_urdf: no URDF at {str(object_file)!r}")
    world = World(world_config)
    try:
        with world.drawing_paused():  # a GUI window draws the team once it is built
            pose = np.asarray(config.object_pose, dtype=float)
            payload = Payload(world, object_file, config.object_mass, pose[:3], rpy_to_quat(pose[3:]))
            robots, grasps = [], []
            # each robot placed before the next loads
            for name, point, normal in zip(config.agent_names, *config.grasp_points()):
                robot = Robot(world, robot_file, name=name)
                robot.set_collision_group()
                if len(config.arm_posture) != robot.n_arm:
                    raise ValueError(f"arm_posture must have {robot.n_arm} values, got {len(config.arm_posture)}")
                offset_p, offset_q = _place_robot(config, robot, point, normal)
                grasps.append(Grasp(robot, payload, offset_p, offset_q, max_force=config.grasp_max_force))
                robots.append(robot)
            _check_no_overlap(config, robots, world_config)
        scene = Scene(world=world, config=config, payload=payload, robots=robots, grasps=grasps)
        scene.update()
        return scene
    except Exception:
        world.close()
        raise
