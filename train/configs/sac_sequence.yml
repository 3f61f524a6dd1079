# SAC on CoopManipSequence-v0 (Stable-Baselines3 keyword arguments, as in rl-zoo).
env_id: CoopManipSequence-v0
wrapper: target_relative   # coopenv.envs.wrappers: features relative to the active target, float32
policy: MlpPolicy
learning_rate: 3.0e-4
buffer_size: 300000
batch_size: 256
learning_starts: 2000
train_freq: 1
gradient_steps: 1
gamma: 0.99
tau: 0.005
ent_coef: auto
policy_kwargs:
  net_arch: [128, 128]
normalize:             # VecNormalize, saved with the model
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
