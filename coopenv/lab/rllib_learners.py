"""RLlib learners for train_multiagent.py (built in the driver's learner; needs Ray and torch)."""

from __future__ import annotations

import torch
from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner

# The parameters of RLlib's default PPO RLModule that only the value function uses (its own
# encoder where ``vf_share_layers`` is false, and its head); the rest is the actor: its encoder,
# the Gaussian's head ``pi`` and, with ``free_log_std``, ``pi.log_std``.
CRITIC_PARAMETER_PREFIXES = ("encoder.critic_encoder.", "vf.")


def critic_parameter_ids(module) -> set[int]:
    """``id`` of each parameter of ``module`` that the value function alone uses."""
    return {id(p) for name, p in module.named_parameters() if name.startswith(CRITIC_PARAMETER_PREFIXES)}


class CriticWarmupPPOTorchLearner(PPOTorchLearner):
    """RLlib's PPO torch learner that can hold the actor of chosen modules while their critic
    learns (``critic_warmup`` in train_multiagent.py's configs): for a held module every gradient
    but the value function's is replaced by zeros before clipping and the optimizer step, so
    Adam's moments of the actor stay zero and its parameters do not move at all. A policy started
    from a clone keeps acting as the clone while its critic is fitted to that policy's returns;
    PPO's first updates of the actor then see advantages of a trained critic instead of an
    untrained one's noise."""

    def build(self) -> None:
        super().build()
        self.actors_held: frozenset[str] = frozenset()

    def hold_actors(self, module_ids) -> None:
        """Hold these modules' actors from the next update on (an empty set releases them)."""
        unknown = set(module_ids) - set(self.module.keys())
        if unknown:
            raise ValueError(f"hold_actors: no module {sorted(unknown)} in {sorted(self.module.keys())}")
        self.actors_held = frozenset(module_ids)

    def postprocess_gradients_for_module(self, *, module_id, config=None, module_gradients_dict):
        if module_id in self.actors_held:
            critic = critic_parameter_ids(self.module[module_id])
            module_gradients_dict = {
                ref: grad if grad is None or id(ref) in critic else torch.zeros_like(grad)
                for ref, grad in module_gradients_dict.items()
            }
        return super().postprocess_gradients_for_module(
            module_id=module_id, config=config, module_gradients_dict=module_gradients_dict)
