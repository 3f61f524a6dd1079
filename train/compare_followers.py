"""How far training moved raw-wrench followers from their clone, in newtons.

    python train/compare_followers.py --clone runs/follower_clone --checkpoints runs/team/checkpoints/iter_10

The same as ``coopenv compare-followers``: the options are those of :mod:`coopenv.lab.compare_followers` (``--help``).
"""

import sys

from coopenv.lab.compare_followers import main

if __name__ == "__main__":
    sys.exit(main())
