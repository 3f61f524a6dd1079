"""Train a learned leader on CoopManip-v0 or a variant with Stable-Baselines3 (PPO or SAC).

    python train/train_leader.py --algo ppo --task reach --n-envs 2 --out runs/ppo_reach

The same as ``coopenv train-leader``: the options are those of :mod:`coopenv.lab.train_leader` (``--help``).
"""

import sys

from coopenv.lab.train_leader import main

if __name__ == "__main__":
    sys.exit(main())
