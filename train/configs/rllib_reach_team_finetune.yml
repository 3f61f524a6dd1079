# RLlib PPO (new API stack) for raw-wrench followers cloned from the paper's and then trained by PPO on their
# own reward (the team's STL reward and the role term) beside a learned leader: --roles follower leader with
# --init-followers (train/clone_followers.py's folder) and --init-leader (a finished rllib_reach_team_cloned.yml
# run's checkpoints/best, frozen here). The env is rllib_reach_team_cloned.yml's, so that leader sees what it
# learned on. Started cold, PPO's first updates undid the clone (its critic untrained, the leader learning
# beside it: the weight share lost within 80k env steps, docs/multi-agent.md); here the followers' actor is
# held while their critic learns the clone's returns (critic_warmup), then fine-tuned at a tenth of the step
# size. Tried (docs/multi-agent.md): the followers met every target while held, and none after 10 iterations
# of PPO (load share -0.76 to 1.99, 53 cm of drift): the warm-up did not keep the clone either.
# With the last lr point at 3e-6 the same (0/10 after 10 iterations, 54 cm); both tries' first released
# iteration updated at 3e-4 (below). With the drop ending at 40k, 3e-5 from the first released update: 0/10
# after 10 iterations again (21 cm of drift, 0.35 N of push at rest).
training:                      # PPOConfig.training
  lr:                          # piecewise-linear in env steps (RLlib's schedule): the followers' critic warms
    - [0, 3.0e-4]              # up at the team's step size, then the released actor is fine-tuned at a tenth.
    - [36000, 3.0e-4]          # RLlib sets an update's lr from the env steps sampled before it, so the drop
    - [40000, 3.0e-5]          # ends at the warm-up's 40k (train_multiagent.iteration_lr): placed at 40k-44k, as
                               # in the two tries above, the first released iteration updated at 3e-4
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
  follower: -3.0               # std 0.05 of an action unit (0.8 N): PPO's exploration around the clone
frozen_roles: [leader]         # the leader acts as --init-leader started it (a finished team's), never trained
critic_warmup:                 # training iterations in which a role's critic learns and its actor is held
  follower: 10                 # 40k env steps, the lr schedule's warm-up
