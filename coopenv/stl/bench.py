"""STL speed figures: the paper formula on a 350 s x 240 Hz trace, offline and online.

``python -m coopenv.stl.bench --oracle`` also times rtamt (if installed) on the same trace.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from .monitor import OnlineMonitor
from .parser import parse
from .tasks import PAPER_FORMULA

RATE = 240.0
DURATION = 350.0


def _trace():
    times = np.arange(0.0, DURATION + 0.5 / RATE, 1.0 / RATE)
    p = np.zeros((times.shape[0], 3))
    p[:, 0] = np.sin(times / 30.0)
    p[:, 1] = np.cos(times / 45.0)
    p[:, 2] = 0.4
    return times, p


def stl_offline_ms(repeats: int = 5) -> float:
    f = parse(PAPER_FORMULA)
    times, p = _trace()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        f.robustness(times, {"p": p})
        best = min(best, time.perf_counter() - t)
    return best * 1e3


def stl_online_us(repeats: int = 3) -> float:
    f = parse(PAPER_FORMULA)
    times, p = _trace()
    samples = [{"p": row} for row in p]
    best = np.inf
    for _ in range(repeats):
        mon = OnlineMonitor(f, 1.0 / RATE)
        t = time.perf_counter()
        for s in samples:
            mon.update(s)
        best = min(best, (time.perf_counter() - t) / len(samples))
    return best * 1e6


def rtamt_offline_ms() -> float:
    import rtamt

    times, p = _trace()
    spec = rtamt.StlDiscreteTimeSpecification()
    for name in ("x", "y", "z"):
        spec.declare_var(name, "float")
    import re

    # rtamt needs interval bounds that are exact multiples of its sampling period: give it
    # sample indices (period 1) and the bounds in samples.
    spec.set_sampling_period(1, "s", 0.1)
    text = re.sub(
        r"([FG])\[([^,\]]+),([^\]]+)\]",
        lambda m: f"{'eventually' if m.group(1) == 'F' else 'always'}[{round(float(m.group(2)) * RATE)},{round(float(m.group(3)) * RATE)}]",
        PAPER_FORMULA,
    )

    def ball(m):
        c = [float(v) for v in m.group(1).split(",")]
        return f"(sqrt((x - {c[0]})*(x - {c[0]}) + (y - {c[1]})*(y - {c[1]}) + (z - {c[2]})*(z - {c[2]}))"

    text = re.sub(r"\(norm\(p - \[([^\]]+)\]\)", ball, text).replace("&", "and")
    spec.spec = text
    spec.parse()
    data = {"time": list(range(times.shape[0])), "x": p[:, 0].tolist(), "y": p[:, 1].tolist(), "z": p[:, 2].tolist()}
    t = time.perf_counter()
    out = spec.evaluate(data)
    elapsed = time.perf_counter() - t
    ours = parse(PAPER_FORMULA).robustness(times, {"p": p})
    if abs(out[0][1] - ours) > 1e-6:
        raise AssertionError(f"rtamt {out[0][1]} != coopenv {ours}")
    return elapsed * 1e3


BENCHES = {
    "stl_offline_ms": ("ms", "paper formula robustness on a 350 s x 240 Hz trace (84001 samples)", stl_offline_ms),
    "stl_online_us": ("us", "online monitor, per sample, paper formula at 240 Hz", stl_online_us),
}

if __name__ == "__main__":
    print(f"stl_offline_ms {stl_offline_ms():.3f}")
    print(f"stl_online_us  {stl_online_us():.3f}")
    if "--oracle" in sys.argv:
        print(f"rtamt_offline_ms {rtamt_offline_ms():.1f}")
