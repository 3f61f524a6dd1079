"""Learning curves of SB3 runs on held-out task seeds, against env steps and wall-clock minutes.

    python train/curves.py --runs runs/ppo_reach_s0 --episodes 20 --out docs/curve_reach.png

The same as ``coopenv curves``: the options are those of :mod:`coopenv.lab.curves` (``--help``).
"""

import sys

from coopenv.lab.curves import main

if __name__ == "__main__":
    sys.exit(main())
