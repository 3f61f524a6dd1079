# RLlib's PPO (new API stack) as every rllib_*.yml runs it: the PPOConfig sections they share.
training:                      # PPOConfig.training
  lr: 3.0e-4                   # Adam's step size (a number, or a schedule [[env_steps, lr], ...])
  gamma: 0.99                  # discount
  lambda_: 0.95                # GAE's lambda
  clip_param: 0.2              # PPO's ratio clip
  entropy_coeff: 0.0           # no entropy bonus: the exploration noise is log_std_init's
  vf_loss_coeff: 0.5           # the value loss's weight
  grad_clip: 0.5               # gradient norm clip
  train_batch_size_per_learner: 4000   # env steps per iteration (every agent's sample of each; run.json counts them)
  minibatch_size: 256          # SGD minibatch
  num_epochs: 10               # passes over each batch
env_runners:                   # PPOConfig.env_runners (besides num_env_runners)
  num_envs_per_env_runner: 1   # envs each sampling actor steps together (one forward pass for all)
  rollout_fragment_length: auto
model:                         # DefaultModelConfig
  fcnet_hiddens: [128, 128]    # two hidden layers for the actor and, apart, for the critic
  fcnet_activation: tanh
  vf_share_layers: false       # actor and critic apart (critic_warmup needs it)
