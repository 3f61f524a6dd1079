"""Train followers and/or a leader on the ParallelEnv with RLlib's PPO.

    python train/train_multiagent.py --roles follower leader --task reach --iterations 50 --out runs/team

The same as ``coopenv train-team``: the options are those of :mod:`coopenv.lab.train_multiagent` (``--help``).
"""

import sys

from coopenv.lab.train_multiagent import main

if __name__ == "__main__":
    sys.exit(main())
