# RLlib PPO (new API stack) on coopenv.parallel_env(task="reach"): PPOConfig keyword sections.
training:                      # PPOConfig.training
  lr: 3.0e-4
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  entropy_coeff: 0.0
  vf_loss_coeff: 0.5
  grad_clip: 0.5
  train_batch_size_per_learner: 4000   # env steps per iteration (every agent's sample of each; run.json counts them)
  minibatch_size: 256
  num_epochs: 10
env_runners:                   # PPOConfig.env_runners (besides num_env_runners)
  num_envs_per_env_runner: 1
  rollout_fragment_length: auto
model:                         # DefaultModelConfig
  fcnet_hiddens: [128, 128]
  fcnet_activation: tanh
  vf_share_layers: false
env_kwargs:                    # extra coopenv.parallel_env keywords (EnvConfig fields), and
  leader_wrapper: target_relative  # a learned leader's features (coopenv.envs.wrappers.LeaderFeatures),
                                   # as CoopManip-v0's PPO leaders; kept only where the leader learns
  follower_role:               # the followers' role term (coopenv.envs.FollowerRoleConfig): load share,
    weight: 0.2                # internal wrench, rest while the leader is idle; leaders never get it
  release:                     # release phases after the horizon, the leader idle (ReleaseConfig);
    probability: 0.5           # train_multiagent.py keeps them only where followers learn
    seconds: [5.0, 20.0]
  residual_force_limit: 1.0    # a follower's residual: 1 N / 0.125 N m an action unit (the env's
  residual_moment_limit: 0.125 # default 4 N is 16 times a follower's share of the slab's weight)
