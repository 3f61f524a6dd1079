"""The paper's Section VI simulation: two adaptive stiffness followers and one PPC leader.

    python baselines/ppc_leader.py [--duration 350] [--out runs/ppc_paper] [--task paper]

The same as ``coopenv ppc``: the options are those of :mod:`coopenv.lab.ppc_leader` (``--help``).
"""

import sys

from coopenv.lab.ppc_leader import main

if __name__ == "__main__":
    sys.exit(main())
