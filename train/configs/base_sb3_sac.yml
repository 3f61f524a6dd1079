# Stable-Baselines3's SAC as every sac_*.yml runs it (its keyword arguments, as in rl-zoo).
policy: MlpPolicy
learning_rate: 3.0e-4  # Adam's step size
buffer_size: 300000    # replay buffer (transitions)
batch_size: 256        # minibatch
learning_starts: 2000  # env steps before the first update
train_freq: 1          # an update every env step ...
gradient_steps: 1      # ... of one gradient step
gamma: 0.99            # discount
tau: 0.005             # target networks' Polyak factor
ent_coef: auto         # the entropy temperature, learned
policy_kwargs:
  net_arch: [128, 128]
normalize:             # VecNormalize, saved with the model
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
