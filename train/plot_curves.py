"""Learning curves of several RLlib runs drawn over each other.

    python train/plot_curves.py CURVE.json [CURVE.json ...] --out curves.png

The same as ``coopenv plot-curves``: the options are those of :mod:`coopenv.lab.plot_curves` (``--help``).
"""

import sys

from coopenv.lab.plot_curves import main

if __name__ == "__main__":
    sys.exit(main())
