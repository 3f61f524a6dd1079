"""BenchMARL's MAPPO on a coopenv team task, the actors exported for the benchmark.

    python train/benchmarl_mappo.py --out runs/mappo --frames 200000 --followers-only

then ``coopenv benchmark --suite team-reach --policy follower=runs/mappo/policy/policy.py:follower``.
Needs the marl extra (``pip install "coopenv[marl]"``).
"""

import argparse
import json
import sys
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="the run's folder")
    ap.add_argument("--task", default="team_reach", help="a CoopManipTask member, lower case (default team_reach)")
    ap.add_argument("--frames", type=int, default=200_000, help="env steps to train for (default 200000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=int, default=4, help="envs per collector (default 4)")
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--followers-only", action="store_true",
                    help="the PPC leader runs inside (baseline_roles=['leader']): the followers are the one group")
    args = ap.parse_args(argv)
    from coopenv.lab.benchmarl_task import train_mappo

    config = {"baseline_roles": ["leader"]} if args.followers_only else None
    start = time.perf_counter()
    experiment = train_mappo(args.out, args.task, args.frames, args.seed, args.envs, lr=args.lr, config=config)
    wall = time.perf_counter() - start
    record = {"algorithm": "mappo (BenchMARL)", "task": args.task, "frames": args.frames,
              "frames_done": int(experiment.total_frames), "interrupted": getattr(experiment, "interrupted", False),
              "seed": args.seed,
              "envs": args.envs, "lr": args.lr, "config": config, "wall_seconds": wall,
              "command": "python train/benchmarl_mappo.py " + " ".join(argv if argv is not None else sys.argv[1:])}
    (Path(args.out) / "run.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"MAPPO: {experiment.total_frames} frames in {wall:.0f} s; the actors in {args.out}/policy")
    return 0


if __name__ == "__main__":
    sys.exit(main())
