# PPO on CoopManipUntil-v0 from the smooth reward alone (no shaping, no expert): ppo_until.yml's PPO, observation and
# budget, for the reward-semantics comparison (docs/training.md, "Learning from robustness alone").
base: ppo_until.yml
unset: [env_kwargs.conjunct_potential, env_kwargs.potential_discount]
env_kwargs:
  reward_mode: smooth   # coopenv.stl.monitor: the step differences of the smooth value of the held trace
