"""Leaders learned from PPC's demonstrations: behaviour cloning, DAgger, and PPO fine-tuned from the clone.

    python train/imitate.py --method bc --task reach --collect 200 --jobs 2 --out runs/bc_reach

The same as ``coopenv imitate``: the options are those of :mod:`coopenv.lab.imitate` (``--help``).
"""

import sys

from coopenv.lab.imitate import main

if __name__ == "__main__":
    sys.exit(main())
