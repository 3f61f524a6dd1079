# PPO on CoopManipAvoid-v0 from the dense robustness reward alone (no shaping, no expert): ppo_avoid.yml's PPO, observation and
# budget, for the reward-semantics comparison (docs/training.md, "Learning from robustness alone").
base: ppo_avoid.yml
unset: [env_kwargs.conjunct_potential, env_kwargs.potential_discount]
env_kwargs:
  reward_mode: dense   # coopenv.stl.monitor: the step differences of the dense value of the held trace
