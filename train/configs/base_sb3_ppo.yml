# Stable-Baselines3's PPO as every ppo_*.yml runs it (its keyword arguments, as in rl-zoo).
policy: MlpPolicy
n_steps: 512           # per environment; rollout = n_steps x n_envs
batch_size: 256        # minibatch
n_epochs: 10           # passes over each rollout
gamma: 0.99            # discount
gae_lambda: 0.95       # GAE's lambda
learning_rate: 3.0e-4  # Adam's step size
clip_range: 0.2        # PPO's ratio clip
ent_coef: 0.0          # no entropy bonus
max_grad_norm: 0.5     # gradient norm clip
policy_kwargs:
  net_arch: [128, 128] # two hidden layers, actor and critic apart
  log_std_init: -1.0   # start with modest exploration: actions are wrench fractions
normalize:             # VecNormalize, saved with the model
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
