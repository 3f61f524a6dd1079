"""Episodes in worker processes: the one mapper every evaluation, collection and docs script uses."""

from __future__ import annotations

import importlib.util
import multiprocessing

__all__ = ["one_thread", "map_jobs"]


def one_thread() -> None:
    """Batch-of-one inference wants one torch thread: more only contend with the simulation (with two
    processes on two cores, torch's default made an episode 4x slower). Without torch installed (a
    plain install running PPC) there is nothing to set."""
    if importlib.util.find_spec("torch") is None:
        return
    import torch

    torch.set_num_threads(1)


def map_jobs(run, requests: list, jobs: int = 1, start_method: str = "fork") -> list:
    """``[run(r) for r in requests]``, in order; ``jobs > 1`` in that many processes (one torch thread
    each), forked or, with ``start_method="spawn"``, fresh interpreters (for a parent whose threads
    must not be forked: a Ray driver). ``run`` is a module-level function, so that it reaches the
    workers."""
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be a positive int, got {jobs!r}")
    one_thread()
    if jobs == 1 or len(requests) <= 1:
        return [run(r) for r in requests]
    with multiprocessing.get_context(start_method).Pool(min(jobs, len(requests)), initializer=one_thread) as pool:
        return pool.map(run, requests, chunksize=1)
