# PPO on CoopManipReach-v0: the PPO block of base_sb3_ppo.yml, the task's env and step budget.
base: base_sb3_ppo.yml
env_id: CoopManipReach-v0
wrapper: target_relative   # coopenv.envs.wrappers: features relative to the active target, float32
n_timesteps: 550000    # the run's env steps (--timesteps overrides): the contract, on any machine
sampling:              # coopenv.lab.sampling: each worker runs the policy itself and collects whole segments
  envs_per_worker: 1   # --n-envs 2: two workers, one env each
  overlap: true        # the next segment is collected while PPO trains on the last (policy lag one update)
