# RLlib PPO (new API stack) for the whole team learned with no analytic controller anywhere, the followers
# a clone of the paper's: rllib_reach_team_wrench.yml (raw-wrench followers, no law inside), run with
# train_multiagent.py --init-followers on train/clone_followers.py's folder (the follower network regressed
# on the paper's followers' actions beside the PPC leader, made with this file). The followers act with
# the clone and are not trained (frozen_roles) while the leader learns beside them: fine-tuned by PPO at a
# tenth of the leader's step size (role_training follower lr 3e-5, log std -2.5), their critic untrained,
# they lost the weight share within 80k env steps (docs/multi-agent.md).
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
  num_envs_per_env_runner: 2   # two envs a runner, one forward pass for both: 8 iterations (32k env steps)
                               # in 88-93 s against 103 s with one (2 runners, 2 cores; docs/multi-agent.md)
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
    rest_speed: 0.005          # the object's speed (m/s) that costs one unit while the leader is idle
  release:                     # release phases after the horizon, the leader idle (ReleaseConfig);
    probability: 0.5           # train_multiagent.py keeps them only where followers learn
    seconds: [5.0, 20.0]
  follower_action: wrench      # a follower's action is its raw wrench (EnvConfig.follower_action)
  leader_start_delay: 0.6      # leader agents held at zero meanwhile: the followers learn the weight at rest
  leader_action: force         # the leader agent pushes with a force alone, no moment (EnvConfig.leader_action):
                               # with its wrench the learned leader turned the slab 43 deg on average and
                               # handed it over turning, the bases circling, and the team coasted 6.2 cm
  leader_role:                 # the learned leader's cost (coopenv.envs.LeaderRoleConfig): effort over 64 N,
    weight: 0.03               # the team's internal force over 10 N, object speed over 5 mm/s while idle;
                               # the PPC leader would pay ~0.24 of a ~0.9 return (20 s released), the
                               # leader learned without it ~1.5 (it pushed through the followers' damping);
                               # 0.01 left 6.8 N of squeeze and 7.2 cm of drift (docs/multi-agent.md)
                               # (a handover part, the force held in the last 4 s over 1 N at weight 2, was
                               # tried: 50/50 met, 3.3 N, but 10.3 cm of drift; and spin 1 with level 0.5,
                               # tried: 2/50 met in 800k steps; docs/multi-agent.md)
observation_filter:            # RLlib's MeanStdFilter connector: each agent's observation standardised by
  clip: 10.0                   # running statistics (saved in the checkpoint, applied by load_policies)
log_std_init:                  # a free log std per role started here (RLlib's default 0: std 1.0)
  follower: -4.0               # std 0.018 of an action unit (0.3 N): the frozen clone samples near its mean
  leader: -1.0                 # std 0.37, as rllib_reach_team.yml
frozen_roles: [follower]       # learned roles that act as --init-followers started them, never trained
