# PPO on CoopManipEither-v0 (either of two targets, then hold), on the formula-generic observation.
# The reach config's hyperparameters and step budget, with each conjunct's loss charged when it happens.
base: ppo_reach.yml
env_id: CoopManipEither-v0
wrapper: predicates   # coopenv.envs.wrappers.PredicateObservation: the predicate block, no funnel target
env_kwargs:
  conjunct_potential: 1.0  # shaping by the sum of the conjuncts' held robustness (coopenv.stl.shaping) ...
  potential_discount: 1.0  # ... undiscounted, kept at the end: a bonus on every conjunct's final robustness
