# PPO on CoopManipAvoid-v0 (reach and hold round an obstacle), on the formula-generic observation.
# The reach config's hyperparameters and step budget, each conjunct's loss charged when it happens.
base: ppo_reach.yml
env_id: CoopManipAvoid-v0
wrapper: predicates   # coopenv.envs.wrappers.PredicateObservation: the predicate block, no funnel target
env_kwargs:
  conjunct_potential: 1.0  # shaping by the sum of the conjuncts' held robustness (coopenv.stl.shaping) ...
  potential_discount: 1.0  # ... undiscounted, kept at the end: a bonus on every conjunct's final robustness
