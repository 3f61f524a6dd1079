"""How busy SB3 training keeps the cores: PPO's env steps per second against the env alone.

    python train/throughput.py

The same as ``coopenv throughput``: the options are those of :mod:`coopenv.lab.throughput` (``--help``).
"""

import sys

from coopenv.lab.throughput import main

if __name__ == "__main__":
    sys.exit(main())
