"""RLlib connectors for train_multiagent.py (imported by the env runners; needs Ray)."""

from __future__ import annotations

from typing import Any

import tree
from ray.rllib.connectors.env_to_module.mean_std_filter import MeanStdFilter, _MeanStdFilter
from ray.rllib.utils.filter import RunningStat


class PerAgentMeanStdFilter(MeanStdFilter):
    """RLlib's MeanStdFilter whose :meth:`merge_states` (the driver pooling its env runners'
    statistics) checks and merges each agent against that agent's own state. RLlib's compares
    every agent with the first agent's shape, so a team whose agents observe different sizes (a
    leader's 17 features, a follower's 28) fails its assertion; filtering and state are RLlib's
    (checkpoints keep them under this class's name)."""

    def merge_states(self, states: list[dict[str, Any]]) -> dict[str, Any]:
        if self._filters is None:
            self._init_new_filters()
        for state in states:
            for agent_id, agent_state in state.items():
                ref = states[0][agent_id]
                for key in ("de_mean_to_zero", "de_std_to_one", "clip_by_value"):
                    if agent_state[key] != ref[key]:
                        raise ValueError(f"observation filter of {agent_id!r}: env runners disagree on {key}")
                if list(agent_state["shape"]) != list(ref["shape"]):
                    raise ValueError(f"observation filter of {agent_id!r}: env runners disagree on its shape")
                merged = _MeanStdFilter(ref["shape"], demean=ref["de_mean_to_zero"], destd=ref["de_std_to_one"],
                                        clip=ref["clip_by_value"])
                merged.buffer = tree.unflatten_as(agent_state["shape"],
                                                  [RunningStat.from_state(s) for s in agent_state["running_stats"]])
                self._filters[agent_id].apply_changes(merged, with_buffer=False)
        return MeanStdFilter._get_state_from_filters(self._filters)
