"""Lead the team from the keyboard (or a scripted device) and record the demonstration.

    python baselines/teleop_leader.py --task reach

The same as ``coopenv teleop``: the options are those of :mod:`coopenv.lab.teleop_leader` (``--help``).
"""

import sys

from coopenv.lab.teleop_leader import main

if __name__ == "__main__":
    sys.exit(main())
