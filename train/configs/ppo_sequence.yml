# PPO on CoopManipSequence-v0 (Stable-Baselines3 keyword arguments, as in rl-zoo).
env_id: CoopManipSequence-v0
wrapper: target_relative   # coopenv.envs.wrappers: features relative to the active target, float32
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
sampling:                  # train/sampling.py: each worker runs the policy itself and collects whole segments
  envs_per_worker: 1
  overlap: true            # the next segment is collected while PPO trains on the last (policy lag one update)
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
