"""Speed of the paper's closed loop: the full 350 s Section VI run (2 followers + 1 PPC leader)."""

from __future__ import annotations

import time

from ..envs.core import CoopSimulation, SimulationConfig
from ..stl.funnels import paper_funnel_schedule
from .follower import AdaptiveStiffnessFollower
from .leader import PrescribedPerformanceLeader


def paper_real_time_factor(duration: float = 350.0) -> float:
    """Simulated seconds per wall second, observation -> policies -> actuation -> physics."""
    sim = CoopSimulation(SimulationConfig())
    followers = [AdaptiveStiffnessFollower() for _ in range(sim.n_followers)]
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    nf = sim.n_followers
    n = int(round(duration / sim.dt))
    t = time.perf_counter()
    for _ in range(n):
        wrenches = [f.act(sim.observation(i)) for i, f in enumerate(followers)]
        wrenches.append(leader.act(sim.observation(nf)))
        sim.step(wrenches)
        if sim.health() is not None:
            raise RuntimeError(f"the paper run failed: {sim.health()} at t={sim.time:.2f}")
    wall = time.perf_counter() - t
    sim.close()
    return duration / wall


BENCHES = {
    "paper_real_time_factor": ("x", "the full 350 s paper run, simulated / wall seconds", paper_real_time_factor),
}
