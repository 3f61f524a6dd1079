"""Learning curves of several runs drawn over each other (seeds of one role set, say).

Each input is the ``curve.json`` that ``python train/evaluate_multiagent.py --run RUN --curve
--out DIR`` writes in DIR; the figure has the same five panels as that command's ``curve.png``
(held-out satisfaction, load share, internal force, speed and drift after the release, against
env steps), one line a run::

    python train/plot_curves.py runs/team_s0/curve/curve.json runs/team_s1/curve/curve.json \\
        --labels "seed 0" "seed 1" --out docs/learning_curve_team_seeds.png

With ``--validation`` the inputs are run folders trained with ``--validate-episodes`` and the
figure is their validation on training seeds (the fraction of episodes meeting the role set's
targets at each saved checkpoint, against env steps and wall minutes, the kept one ringed)::

    python train/plot_curves.py --validation runs/rllib_leader_s2 runs/team_s1 --out docs/validation.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .evaluate_multiagent import plot_curve, plot_validation


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("curves", nargs="+", type=Path,
                    help="curve.json files of evaluate_multiagent.py --curve (--validation: run folders)")
    ap.add_argument("--validation", action="store_true",
                    help="draw the runs' validation on training seeds (train_multiagent.py --validate-episodes)")
    ap.add_argument("--labels", nargs="+", default=None, help="one name a curve (default the run folders' names)")
    ap.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = ap.parse_args(argv)
    if args.labels is not None and len(args.labels) != len(args.curves):
        ap.error(f"--labels: {len(args.labels)} names for {len(args.curves)} curves")
    curves = []
    for path in args.curves:
        path = path / "run.json" if args.validation else path
        if not path.is_file():
            ap.error(f"curves: no file {path}")
        curves.append(json.loads(path.read_text()))
    try:
        if args.validation:
            labels = plot_validation(curves, args.out, args.labels or [p.name for p in args.curves])
        else:
            labels = plot_curve(curves, args.out, args.labels)
    except ValueError as exc:
        ap.error(str(exc))
    print(f"{args.out}: {', '.join(labels)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
