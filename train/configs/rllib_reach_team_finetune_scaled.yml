# rllib_reach_team_finetune.yml with the followers' action unit scaled to what they use: an action of 1 is
# 1 N and 0.25 N m (follower_force_limit, follower_moment_limit; 16 N and 2 N m elsewhere). The paper's
# followers beside the noisy PPC leader of the clone's collection stay under 0.49 N and 0.15 N m, so nothing
# they do is clipped, and an update of the followers' actor moves 16 times fewer newtons: Adam moves each
# parameter by up to about the step size per update, and the release asks for a bias of a few millinewtons
# (docs/multi-agent.md). The clone is made with this file (train/clone_followers.py --config), so it is fitted
# in these units; the leader is a finished rllib_reach_team_cloned.yml run's (--init-leader), whose features
# do not depend on the followers' units.
training:                      # PPOConfig.training
  lr:                          # piecewise-linear in env steps (RLlib's schedule): the followers' critic warms
    - [0, 3.0e-4]              # up at the team's step size, then the released actor is fine-tuned at a tenth.
    - [36000, 3.0e-4]          # RLlib sets an update's lr from the env steps sampled before it, so the drop
    - [40000, 3.0e-5]          # ends at the warm-up's 40k (train_multiagent.iteration_lr)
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
    rest_speed: 0.005          # the object's speed (m/s) that costs one unit while the leader is idle
  release:                     # release phases after the horizon, the leader idle (ReleaseConfig);
    probability: 0.5           # train_multiagent.py keeps them only where followers learn
    seconds: [5.0, 20.0]
  follower_action: wrench      # a follower's action is its raw wrench (EnvConfig.follower_action)
  follower_force_limit: 1.0    # the force an action of 1 means (N); the paper's followers use < 0.5 N here
  follower_moment_limit: 0.25  # the moment (N m); theirs < 0.15 N m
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
log_std_init:                  # the followers' free log std started here (the leader keeps its checkpoint's)
  follower: -3.0               # std 0.05 of an action unit (0.05 N in these units): exploration around the clone
frozen_roles: [leader]         # the leader acts as --init-leader started it (a finished team's), never trained
critic_warmup:                 # training iterations in which a role's critic learns and its actor is held
  follower: 10                 # 40k env steps, the lr schedule's warm-up
