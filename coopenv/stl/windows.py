"""Windowed extrema in O(N): the van Herk / Gil-Werman algorithm, and the bounded-until kernel.

All windows are cut at the end of the trace: samples past the end are ignored, and a window with
no sample left gives the operator's identity (+inf for min, -inf for max).
"""

from __future__ import annotations

import numpy as np

__all__ = ["sliding_min", "sliding_max", "window_min", "window_max", "until_kernel"]


def sliding_min(x: np.ndarray, width: int) -> np.ndarray:
    """y[k] = min(x[k : k + width]) (cut at the end), in O(N) for any width."""
    n = x.shape[0]
    if width <= 1 or n == 0:
        return x.copy()
    nb = -(-(n + width - 1) // width)
    padded = np.full(nb * width, np.inf)
    padded[:n] = x
    blocks = padded.reshape(nb, width)
    prefix = np.minimum.accumulate(blocks, axis=1).ravel()
    suffix = np.minimum.accumulate(blocks[:, ::-1], axis=1)[:, ::-1].ravel()
    return np.minimum(suffix[:n], prefix[width - 1 : width - 1 + n])


def sliding_max(x: np.ndarray, width: int) -> np.ndarray:
    """y[k] = max(x[k : k + width]) (cut at the end)."""
    return -sliding_min(-x, width)


def window_min(x: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """y[k] = min(x[k + lo : k + hi + 1]); +inf where the window holds no sample."""
    n = x.shape[0]
    out = np.full(n, np.inf)
    if lo < n:
        out[: n - lo] = sliding_min(x[lo:], hi - lo + 1)
    return out


def window_max(x: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """y[k] = max(x[k + lo : k + hi + 1]); -inf where the window holds no sample."""
    return -window_min(-x, lo, hi)


def _shift(x: np.ndarray, s: int, fill: float) -> np.ndarray:
    """x[k + s], padded with ``fill`` past the end."""
    if s == 0:
        return x
    out = np.full_like(x, fill)
    if s < x.shape[0]:
        out[: x.shape[0] - s] = x[s:]
    return out


def until_kernel(phi: np.ndarray, psi: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """rho[k] = max_{j in [k+lo, k+hi]} min(psi[j], min_{i in [k, j)} phi[i]) (strict until).

    Computed in O(N log W) array operations by composing window chunks: for chunks of lengths L1
    then L2, V_{L1+L2}(m) = max(V_L1(m), min(P_L1(m), V_L2(m + L1))) and
    P_{L1+L2}(m) = min(P_L1(m), P_L2(m + L1)), with V_1 = psi and P_1 = phi; then
    rho[k] = min(P_lo(k), V_{hi-lo+1}(k + lo)).
    """
    n = phi.shape[0]
    length = hi - lo + 1

    def compose(a, b):
        (va, pa, la), (vb, pb, _lb) = a, b
        return (
            np.maximum(va, np.minimum(pa, _shift(vb, la, -np.inf))),
            np.minimum(pa, _shift(pb, la, np.inf)),
            la + _lb,
        )

    acc = None
    power = (psi.astype(float), phi.astype(float), 1)
    L = length
    while L:
        if L & 1:
            acc = power if acc is None else compose(acc, power)
        L >>= 1
        if L:
            power = compose(power, power)
    v_window = _shift(acc[0], lo, -np.inf)
    prefix_phi = window_min(phi, 0, lo - 1) if lo > 0 else np.full(n, np.inf)
    return np.minimum(prefix_phi, v_window)
