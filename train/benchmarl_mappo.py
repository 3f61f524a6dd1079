"""BenchMARL's MAPPO on a coopenv team task, the actors exported for the benchmark.

    python train/benchmarl_mappo.py --out runs/mappo --frames 48000 --followers-only

then ``coopenv benchmark --suite team-reach --policy follower=runs/mappo/policy/policy.py:follower``.
The same as ``coopenv train-mappo``; the options are :func:`coopenv.lab.benchmarl_task.main`'s.
Needs the marl extra (``pip install "coopenv[marl]"``).
"""

import sys

from coopenv.lab.benchmarl_task import main

if __name__ == "__main__":
    sys.exit(main())
