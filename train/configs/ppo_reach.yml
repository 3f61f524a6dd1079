# PPO on CoopManipReach-v0 (Stable-Baselines3 keyword arguments, as in rl-zoo).
env_id: CoopManipReach-v0
wrapper: target_relative   # coopenv.envs.wrappers: features relative to the active target, float32
n_timesteps: 550000    # the run's env steps (--timesteps overrides): the contract, on any machine
sampling:              # train/sampling.py: each worker runs the policy itself and collects whole segments
  envs_per_worker: 1   # --n-envs 2: two workers, one env each
  overlap: true        # the next segment is collected while PPO trains on the last (policy lag one update)
policy: MlpPolicy
n_steps: 512           # per environment; rollout = n_steps x n_envs
batch_size: 256
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
learning_rate: 3.0e-4
clip_range: 0.2
ent_coef: 0.0
max_grad_norm: 0.5
policy_kwargs:
  net_arch: [128, 128]
  log_std_init: -1.0   # start with modest exploration: actions are wrench fractions
normalize:             # VecNormalize, saved with the model
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
