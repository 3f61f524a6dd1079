"""The summary of episode rows, one implementation for the benchmark and the evaluation scripts:
satisfaction, robustness, effort, failures, constraints, and the means of the per-episode metrics."""

from __future__ import annotations

import math

import numpy as np

from .statistics import iqm, stratified_bootstrap, wilson

__all__ = ["MEANS", "summarise", "finite_mean"]

#: per-episode metrics whose mean over the episodes that report them finite the summary carries
#: (as ``KEY_mean``): the funnel-violation rate, the episode's cost (info["cost"] summed: steps with
#: a hard constraint broken, a torn grasp), the team suites' follower and release metrics, wall time
MEANS = ("violation_rate", "episode_cost", "leader_force", "handover_force_N", "load_share", "internal_force_N",
         "release_speed", "release_drift_m", "release_tilt_deg", "release_turn_deg", "release_spin_deg_s",
         "release_base_speed", "wall_seconds")


def summarise(rows: list[dict]) -> dict:
    """The summary of a result's rows: satisfaction (Wilson interval), robustness mean and IQM with
    stratified-bootstrap intervals, effort, failures; for constraint suites the episodes that broke a
    constraint, for team suites the follower metrics' means. Episodes with no PPC plan are counted."""
    scored = [r for r in rows if "no_baseline" not in r]
    summary: dict = {"episodes": len(rows), "no_baseline": len(rows) - len(scored)}
    if not scored:
        return summary
    n, k = len(scored), int(sum(r["satisfied"] for r in scored))
    rho = np.array([r["robustness"] for r in scored])
    summary.update({
        "satisfaction_rate": k / n, "satisfaction_ci95": list(wilson(k, n)),
        "robustness_mean": float(rho.mean()), "robustness_ci95": list(stratified_bootstrap([rho], np.mean)),
        "robustness_iqm": iqm(rho), "robustness_iqm_ci95": list(stratified_bootstrap([rho], iqm)),
        "robustness_min": float(rho.min()),
        "effort_mean": float(np.mean([r["effort_N"] if "effort_N" in r else r["effort"] for r in scored])),
        "failures": int(sum(r["termination"] is not None for r in scored)),
    })
    costs = [r["constraint_cost"] for r in scored if r.get("constraint_cost") is not None]
    if costs:
        summary["constraint_violations"] = int(sum(costs))
        summary["constraint_margin_min"] = float(min(r["constraint_margin"] for r in scored
                                                     if r.get("constraint_margin") is not None))
    for key in MEANS:
        value = finite_mean(scored, key)
        if math.isfinite(value):
            summary[f"{key}_mean"] = value
    return summary


def finite_mean(rows: list[dict], key: str) -> float:
    """The mean of ``key`` over the rows that report it finite (NaN where none does)."""
    values = [r[key] for r in rows if isinstance(r.get(key), (int, float)) and math.isfinite(r[key])]
    return float(np.mean(values)) if values else math.nan
