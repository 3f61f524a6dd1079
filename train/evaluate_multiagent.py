"""Evaluate an RLlib multi-agent run on held-out task seeds, beside the paper's controllers.

    python train/evaluate_multiagent.py --run runs/team --episodes 50

The same as ``coopenv evaluate-team``: the options are those of :mod:`coopenv.lab.evaluate_multiagent` (``--help``).
"""

import sys

from coopenv.lab.evaluate_multiagent import main

if __name__ == "__main__":
    sys.exit(main())
