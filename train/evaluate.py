"""Benchmark learned leaders against the PPC baseline on the same held-out task seeds.

    python train/evaluate.py --models runs/ppo_reach --task reach --episodes 50

The same as ``coopenv evaluate``: the options are those of :mod:`coopenv.lab.evaluate` (``--help``).
"""

import sys

from coopenv.lab.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
