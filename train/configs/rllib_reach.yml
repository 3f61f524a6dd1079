# RLlib PPO (new API stack) on coopenv.parallel_env(task="reach"): PPOConfig keyword sections.
training:                      # PPOConfig.training
  lr: 3.0e-4
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  entropy_coeff: 0.0
  vf_loss_coeff: 0.5
  grad_clip: 0.5
  train_batch_size_per_learner: 4000   # agent-env steps per iteration, all roles together
  minibatch_size: 256
  num_epochs: 10
env_runners:                   # PPOConfig.env_runners (besides num_env_runners)
  num_envs_per_env_runner: 1
  rollout_fragment_length: auto
model:                         # DefaultModelConfig
  fcnet_hiddens: [128, 128]
  fcnet_activation: tanh
  vf_share_layers: false
env_kwargs: {}                 # extra coopenv.parallel_env keywords (EnvConfig fields)
