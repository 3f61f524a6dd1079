"""The team's payload capacity: the heaviest slab that N followers and one leader can hold.

A slab is *held* when the default followers and the compiled-funnel PPC leader keep it at its start
pose (``F[0,1](B) & G[1,T](B)``, B the 5 cm ball around p_o(0)) for ``duration`` seconds, with
the default followers (the settling band, which carry their share), with every joint torque
inside its rated effort (no torque on its clip) and no failure (torn grasp, drop, blow-up). The
capacity is the heaviest held mass, found by bisection; what limits it is the arms' wrist pitch
joints (2 N m), which carry the object's weight through the edge grasps.

    python -m coopenv.team.capacity            # measure the table (a few minutes)

:data:`PAYLOAD_CAPACITY_KG` is that table as measured; :func:`check_payload` refuses a heavier
mass with one line, at the boundary where a mass enters (the environments' ``object_mass`` and
``mass_range``, ``baselines/ppc_leader.py --mass``).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass

import numpy as np

from ..control import AdaptiveStiffnessFollower, FollowerConfig, PrescribedPerformanceLeader
from ..control.leader import default_leader_config
from ..sim import SceneConfig
from ..sim.objects import BEAM_SIZE, PAPER_OBJECT_SIZE, TABLE_SIZE
from ..stl import compile_funnels, parse
from ..validation import check_int, check_positive
from .config import SimulationConfig
from .loop import CoopSimulation

__all__ = ["HoldResult", "hold_team", "hold_test", "payload_capacity", "PAYLOAD_CAPACITY_KG", "OBJECT_CAPACITY_KG",
           "check_payload"]

#: The heaviest slab (kg) held for 60 s at rated efforts by N followers and one leader, the
#: default followers and the compiled-funnel leader at 16 N (``python -m coopenv.team.capacity``,
#: bisection to 5 g, then rounded down to it).
PAYLOAD_CAPACITY_KG = {2: 0.29, 3: 0.445, 4: 0.59}
#: The same around the beam and the table (:data:`coopenv.sim.objects.BEAM_SIZE`, ``TABLE_SIZE``; the
#: perimeter layout), 60 s holds from 0.05 kg (``python -m coopenv capacity --object 1.5x0.5x0.02 --low 0.05
#: --followers 2 4 6 8``; docs/capacity_objects.json). A follower's wrist pitch limits every entry.
OBJECT_CAPACITY_KG: dict[tuple[float, ...], dict[int, float]] = {
    BEAM_SIZE: {2: 0.135, 4: 0.585, 6: 0.415, 8: 1.18},
    TABLE_SIZE: {2: 0.18, 4: 0.37, 6: 0.56, 8: 0.75},
}


@dataclass(frozen=True)
class HoldResult:
    """One hold test: whether the team held the slab, and what was closest to failing."""

    held: bool
    reason: str | None  # termination reason, "joint_saturated" or None
    max_effort_ratio: float  # the largest |tau| / effort of any joint over the run
    worst_joint: str  # robot and joint index of that ratio
    estimate_error: float  # mean m_hat over m_o / N_f, minus 1, at the end


def hold_team(n_followers: int, mass: float, duration: float = 60.0, follower_config: FollowerConfig | None = None,
              object_size=PAPER_OBJECT_SIZE) -> tuple[CoopSimulation, PrescribedPerformanceLeader]:
    """The team of a hold test, built: ``n_followers`` default followers and one leader around the
    box of ``object_size`` (of ``mass`` kg), and the compiled-funnel PPC leader (16 N) of
    ``F[0,1](B) & G[1,duration](B)``, B the 5 cm ball around the object's start. The caller closes
    the simulation."""
    check_int("n_followers", n_followers, low=1)
    check_positive("mass", mass)
    check_positive("duration", duration)
    scene = SceneConfig(n_followers=n_followers, n_leaders=1, object_mass=mass, object_size=tuple(object_size))
    fcfg = follower_config if follower_config is not None else FollowerConfig()
    sim = CoopSimulation(SimulationConfig(scene=scene), followers=[AdaptiveStiffnessFollower(fcfg)
                                                                    for _ in range(n_followers)])
    try:
        p0 = sim.observation(0)[1:4]
        ball = f"(norm(p - [{p0[0]:.6f},{p0[1]:.6f},{p0[2]:.6f}]) <= 0.05)"
        formula = parse(f"F[0,1]{ball} & G[1,{duration:g}]{ball}")
        gains = default_leader_config(False, 16.0)
        return sim, PrescribedPerformanceLeader(compile_funnels(formula, tuple(p0)), gains)
    except Exception:
        sim.close()
        raise


def hold_test(n_followers: int, mass: float, duration: float = 60.0,
              follower_config: FollowerConfig | None = None, object_size=PAPER_OBJECT_SIZE) -> HoldResult:
    """Hold a box of ``mass`` kg (the paper's slab unless ``object_size``) at its start pose for
    ``duration`` s (see the module docstring)."""
    sim, leader = hold_team(n_followers, mass, duration, follower_config, object_size)
    try:
        effort = np.array([a.effort for a in sim.actuators])
        worst = np.zeros_like(effort)

        def record(s: CoopSimulation) -> None:
            np.maximum(worst, np.abs(s.torques) / effort, out=worst)

        result = sim.rollout(int(round(duration / sim.dt)), leader=leader, record=record)
        i, j = np.unravel_index(int(np.argmax(worst)), worst.shape)
        ratio = float(worst[i, j])
        reason = result.reason or ("joint_saturated" if ratio >= 1.0 - 1e-9 else None)
        share = mass / n_followers
        return HoldResult(reason is None, reason, ratio, f"{sim.names[i]} joint {j}",
                          float(np.mean(sim.mass_estimates) / share - 1.0))
    finally:
        sim.close()


def payload_capacity(n_followers: int, low: float = 0.02, high: float = 2.0, resolution: float = 0.005,
                     duration: float = 60.0, object_size=PAPER_OBJECT_SIZE) -> float:
    """The heaviest mass in [low, high] the team holds (:func:`hold_test`) around the box of
    ``object_size``, by bisection to ``resolution`` kg, rounded down to it. Raises ValueError if even
    ``low`` is not held."""
    def held(mass: float) -> bool:
        return hold_test(n_followers, mass, duration, object_size=object_size).held

    if not held(low):
        raise ValueError(f"n_followers={n_followers}: the team cannot hold even {low} kg")
    if held(high):
        return high
    while high - low > resolution:
        mid = 0.5 * (low + high)
        if held(mid):
            low = mid
        else:
            high = mid
    return math.floor(low / resolution + 1e-9) * resolution


def check_payload(mass: float, n_followers: int, field: str = "object_mass", object_size=PAPER_OBJECT_SIZE) -> None:
    """Raise ValueError, in one line naming ``field``, if ``mass`` exceeds what ``n_followers``
    followers and one leader can hold around ``object_size`` (:data:`PAYLOAD_CAPACITY_KG` for the
    paper's slab, :data:`OBJECT_CAPACITY_KG` for the boxes measured; team sizes beyond a table are
    checked against its largest entry's capacity per follower, scaled; a box not measured against
    the slab's table)."""
    table = OBJECT_CAPACITY_KG.get(tuple(float(v) for v in object_size), PAYLOAD_CAPACITY_KG)
    if n_followers in table:
        capacity = table[n_followers]
    else:
        largest = max(table)
        capacity = table[largest] * min(n_followers, largest) / largest
    if mass > capacity:
        around = "" if table is PAYLOAD_CAPACITY_KG else f" around the {'x'.join(f'{v:g}' for v in object_size)} m box"
        raise ValueError(f"{field}={mass:g} kg is more than {n_followers} followers and one leader can hold{around} "
                         f"({capacity:g} kg at rated efforts, coopenv.team.capacity)")


def main(argv=None) -> int:
    from ..cli import box_size, positive_float, positive_int

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--followers", type=positive_int, nargs="+", default=[2, 3, 4], help="team sizes (default 2 3 4)")
    ap.add_argument("--duration", type=positive_float, default=60.0,
                    help="seconds each payload is held, after the first second's settling (default 60)")
    ap.add_argument("--resolution", type=positive_float, default=0.005, help="the search's step in kg (default 0.005)")
    ap.add_argument("--low", type=positive_float, default=0.02,
                    help="the lightest mass tried, which must be held (default 0.02 kg)")
    ap.add_argument("--object", type=box_size, default=PAPER_OBJECT_SIZE, metavar="LxWxH",
                    help="the carried box in m (default the paper's 0.5x0.5x0.02 slab)")
    args = ap.parse_args(argv)
    if args.duration <= 1.0:
        ap.error(f"--duration must be longer than the first second's settling, got {args.duration:g}")
    table = {}
    for nf in args.followers:
        cap = payload_capacity(nf, low=args.low, resolution=args.resolution, duration=args.duration,
                               object_size=args.object)
        above = hold_test(nf, cap + args.resolution, args.duration, object_size=args.object)
        at = hold_test(nf, cap, args.duration, object_size=args.object)
        table[nf] = cap
        print(json.dumps({"object": list(args.object), "followers": nf, "capacity_kg": round(cap, 6),
                          "at_capacity": at.__dict__, "one_step_above": above.__dict__}), flush=True)
    print(json.dumps({"PAYLOAD_CAPACITY_KG": table}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
