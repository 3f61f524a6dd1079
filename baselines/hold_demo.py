"""The grasped team holding the slab with gravity compensation alone (no task controller).

    python baselines/hold_demo.py

The same as ``coopenv hold-demo``: the options are those of :mod:`coopenv.lab.hold_demo` (``--help``).
"""

from coopenv.lab.hold_demo import main

if __name__ == "__main__":
    main()
