"""Speed figures: ``python -m coopenv.bench`` prints a table, ``--json`` one JSON object.

Each figure is the best of a few repeats on one core (the minimum is the least disturbed by other
load on the machine). Run with ``--only KEY [KEY ...]`` to measure a subset.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from typing import Callable

import numpy as np

#: key -> (unit, description, function); filled by this module and each layer's bench module.
BENCHES: dict[str, tuple[str, str, Callable[[], float]]] = {}


def bench(key: str, unit: str, description: str):
    def register(fn):
        BENCHES[key] = (unit, description, fn)
        return fn

    return register


def _best_of(fn: Callable[[], float], repeats: int = 5) -> float:
    return min(fn() for _ in range(repeats))


def _hold_scene():
    from .actuation import Actuator
    from .sim import build_scene

    scene = build_scene()
    acts = [Actuator(r) for r in scene.robots]
    nf = scene.config.n_followers
    wrenches = [np.zeros(6) for _ in scene.robots]
    for i in range(nf):
        wrenches[i][2] = scene.payload.mass * scene.world.config.gravity / nf
    return scene, acts, wrenches


@bench("raw_step_us", "us", "one stepSimulation of the default grasped scene (2 followers + 1 leader)")
def raw_step_us() -> float:
    scene, acts, wrenches = _hold_scene()
    n = 500

    def once():
        # the scene is actuated as usual (so it holds still); only stepSimulation is timed
        spent = 0.0
        for _ in range(n):
            scene.update()
            for a, w in zip(acts, wrenches):
                a.apply(w)
            t = time.perf_counter()
            scene.world.step()
            spent += time.perf_counter() - t
        return spent / n * 1e6

    try:
        return _best_of(once)
    finally:
        scene.close()


@bench("actuation_step_us", "us", "one full step: read state, actuate every robot, stepSimulation")
def actuation_step_us() -> float:
    scene, acts, wrenches = _hold_scene()
    n = 500

    def once():
        t = time.perf_counter()
        for _ in range(n):
            scene.update()
            for a, w in zip(acts, wrenches):
                a.apply(w)
            scene.world.step()
        return (time.perf_counter() - t) / n * 1e6

    try:
        return _best_of(once)
    finally:
        scene.close()


def _layer_benches() -> dict:
    """The figures of the layers above the simulation (each module lists its own)."""
    from .control.bench import BENCHES as control
    from .envs.bench import BENCHES as envs
    from .stl.bench import BENCHES as stl

    out = dict(BENCHES)
    for layer in (stl, control, envs):
        out.update(layer)
    return out


def main(argv: list[str] | None = None) -> int:
    benches = _layer_benches()
    parser = argparse.ArgumentParser(prog="python -m coopenv.bench", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--only", nargs="+", metavar="KEY", choices=sorted(benches), help="measure these keys only")
    args = parser.parse_args(argv)
    keys = args.only or list(benches)
    results = {}
    for key in keys:
        unit, description, fn = benches[key]
        results[key] = round(float(fn()), 3)
        if not args.json:
            print(f"{key:28s} {results[key]:>12.3f} {unit:6s} {description}", flush=True)
    if args.json:
        results["python"] = platform.python_version()
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
