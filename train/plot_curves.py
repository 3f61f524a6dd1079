"""Learning curves of several runs drawn over each other (seeds of one role set, say).

Each input is the ``curve.json`` that ``python train/evaluate_multiagent.py --run RUN --curve
--out DIR`` writes in DIR; the figure has the same five panels as that command's ``curve.png``
(held-out satisfaction, load share, internal force, speed and drift after the release, against
env steps), one line a run::

    python train/plot_curves.py runs/team_s0/curve/curve.json runs/team_s1/curve/curve.json \\
        --labels "seed 0" "seed 1" --out docs/learning_curve_team_seeds.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from train.evaluate_multiagent import plot_curve  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("curves", nargs="+", type=Path, help="curve.json files of evaluate_multiagent.py --curve")
    ap.add_argument("--labels", nargs="+", default=None, help="one name a curve (default the run folders' names)")
    ap.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = ap.parse_args(argv)
    if args.labels is not None and len(args.labels) != len(args.curves):
        ap.error(f"--labels: {len(args.labels)} names for {len(args.curves)} curves")
    curves = []
    for path in args.curves:
        if not path.is_file():
            ap.error(f"curves: no file {path}")
        curves.append(json.loads(path.read_text()))
    try:
        labels = plot_curve(curves, args.out, args.labels)
    except ValueError as exc:
        ap.error(str(exc))
    print(f"{args.out}: {', '.join(labels)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
