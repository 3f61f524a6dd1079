# PPO on CoopManipSequence-v0: ppo_reach.yml's hyperparameters with a reach curriculum first.
base: ppo_reach.yml
env_id: CoopManipSequence-v0
env_kwargs:
  reward_mode: windowed    # telescoping robustness that scores each window by its own samples
  target_potential: 1.0    # shaping psi = -1.0 |p - active target| (coopenv.stl.shaping) ...
  potential_discount: 1.0  # ... undiscounted: it keeps the maximiser of the final robustness
n_timesteps: 620000        # the run's env steps, the warm-up's included (--timesteps overrides)
warmup:                    # a curriculum: the first steps on single reaches
  env_id: CoopManipReach-v0
  env_kwargs: {}
  timesteps: 360000        # env steps on the warm-up env; the switch is at this count
  after:                   # then fine-tune on the sequences with a smaller step
    learning_rate: 1.0e-4
