"""Raw-wrench followers cloned from the paper's: the start of a team with no analytic controller.

    python train/clone_followers.py --config train/configs/rllib_reach_team_wrench.yml --out runs/follower_clone

The same as ``coopenv clone-followers``: the options are those of :mod:`coopenv.lab.clone_followers` (``--help``).
"""

import sys

from coopenv.lab.clone_followers import main

if __name__ == "__main__":
    sys.exit(main())
