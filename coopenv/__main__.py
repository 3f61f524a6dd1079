"""The ``coopenv`` command line: one subcommand for each job (also ``python -m coopenv``).

    coopenv ppc                      # the paper's Section VI simulation (or any task: --task)
    coopenv train-leader --task reach --n-envs 2 --out runs/ppo_reach
    coopenv train-team --roles follower leader --task reach --out runs/team
    coopenv benchmark --suite reach --policy ppc --jobs 2 --out results/ppc_reach.json
    coopenv evaluate --models runs/ppo_reach --task reach --episodes 50
    coopenv SUBCOMMAND --help        # its own options

Each subcommand runs the ``main`` of one module of the package (listed by ``coopenv --help``); the
scripts in the repository's ``baselines/`` and ``train/`` call the same functions. A subcommand
whose optional dependency is missing is refused in one line that names the extra to install.
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass

from .extras import MissingExtra, require

__all__ = ["SUBCOMMANDS", "main"]


@dataclass(frozen=True)
class Subcommand:
    """One job of the command line: the module whose ``main(argv)`` runs it, what it does, and the
    optional dependencies it cannot start without."""

    module: str
    summary: str
    needs: tuple[str, ...] = ()


SUBCOMMANDS = {
    "ppc": Subcommand("coopenv.lab.ppc_leader", "the paper's simulation: adaptive followers and a PPC leader"),
    "hold-demo": Subcommand("coopenv.lab.hold_demo", "the grasped team holding the slab, no controller on top"),
    "teleop": Subcommand("coopenv.lab.teleop_leader", "lead the team from the keyboard and record demonstrations"),
    "train-leader": Subcommand("coopenv.lab.train_leader", "train a leader with Stable-Baselines3 (PPO or SAC)",
                               ("stable_baselines3", "yaml")),
    "train-mappo": Subcommand("coopenv.lab.benchmarl_task", "BenchMARL's MAPPO on a team task, actors exported",
                              ("benchmarl", "torchrl")),
    "train-team": Subcommand("coopenv.lab.train_multiagent", "train followers and/or a leader with RLlib",
                             ("ray", "torch", "yaml")),
    "benchmark": Subcommand("coopenv.lab.benchmark", "any policy on a named suite of held-out tasks (JSON results)"),
    "report": Subcommand("coopenv.lab.report", "tables and figures from benchmark results"),
    "coverage": Subcommand("coopenv.lab.coverage", "how much of the formula language PPC serves: random "
                           "formulas with witnesses, compiled and run"),
    "sweep": Subcommand("coopenv.lab.sweep", "robustness curves: a suite under one perturbation at a range of levels"),
    "evaluate": Subcommand("coopenv.lab.evaluate", "learned leaders against PPC on held-out tasks",
                           ("stable_baselines3", "yaml")),
    "evaluate-team": Subcommand("coopenv.lab.evaluate_multiagent", "an RLlib team run on held-out tasks",
                                ("ray", "torch")),
    "imitate": Subcommand("coopenv.lab.imitate", "leaders cloned from PPC's demonstrations (BC, DAgger)",
                          ("stable_baselines3", "yaml")),
    "clone-followers": Subcommand("coopenv.lab.clone_followers", "raw-wrench followers cloned from the paper's",
                                  ("ray", "torch", "yaml")),
    "compare-followers": Subcommand("coopenv.lab.compare_followers", "how far training moved followers, in newtons",
                                    ("ray", "torch", "yaml")),
    "curves": Subcommand("coopenv.lab.curves", "learning curves of SB3 runs on held-out tasks",
                         ("stable_baselines3", "yaml", "matplotlib")),
    "plot-curves": Subcommand("coopenv.lab.plot_curves", "several team runs' curves drawn over each other",
                              ("matplotlib",)),
    "throughput": Subcommand("coopenv.lab.throughput", "how busy SB3 training keeps the cores",
                             ("stable_baselines3", "yaml")),
    "datasets": Subcommand("coopenv.datasets", "collect and list Minari datasets of PPC episodes",
                           ("minari", "h5py")),
    "team-datasets": Subcommand("coopenv.multiagent_data", "multi-agent episodes in the documented HDF5 layout",
                                ("h5py",)),
    "bench": Subcommand("coopenv.bench", "speed figures: physics step, closed loop, envs, STL"),
    "capacity": Subcommand("coopenv.team.capacity", "the payload each team size carries at rated efforts"),
    "soak": Subcommand("coopenv.soak", "many randomised episodes, every failure counted"),
}


def _usage() -> str:
    width = max(map(len, SUBCOMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {sub.summary}" for name, sub in SUBCOMMANDS.items())
    return f"usage: coopenv SUBCOMMAND [options]  (coopenv SUBCOMMAND --help)\n\nsubcommands:\n{rows}\n"


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; exit status 2 and one line for an unknown one or a missing extra."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage(), end="")
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    sub = SUBCOMMANDS.get(name)
    if sub is None:
        print(f"coopenv: error: unknown subcommand {name!r} (one of {', '.join(SUBCOMMANDS)})", file=sys.stderr)
        return 2
    try:
        require(*sub.needs, purpose=f"coopenv {name}")
    except MissingExtra as exc:
        print(f"coopenv: error: {exc}", file=sys.stderr)
        return 2
    program = sys.argv[0]
    sys.argv[0] = f"coopenv {name}"  # argparse's prog: usage lines and errors name the subcommand
    try:
        result = importlib.import_module(sub.module).main(rest)
    finally:
        sys.argv[0] = program
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())
