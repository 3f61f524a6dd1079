# RLlib PPO on coopenv.parallel_env(task="reach") with residual followers: each follower's action is a
# wrench added to the paper's law inside the env. The shared PPO block is base_rllib_ppo.yml.
base: base_rllib_ppo.yml
env_kwargs:                    # extra coopenv.parallel_env keywords (EnvConfig fields), and
  leader_wrapper: target_relative  # a learned leader's features (coopenv.envs.wrappers.LeaderFeatures),
                                   # as CoopManip-v0's PPO leaders; kept only where the leader learns
  follower_role:               # the followers' role term (coopenv.envs.FollowerRoleConfig): load share,
    weight: 0.2                # internal wrench, rest while the leader is idle; leaders never get it
  release:                     # release phases after the horizon, the leader idle (ReleaseConfig);
    probability: 0.5           # train_multiagent.py keeps them only where followers learn
    seconds: [5.0, 20.0]       # a phase's length, drawn uniformly (s)
  residual_force_limit: 1.0    # a follower's residual: 1 N / 0.125 N m an action unit (the env's
  residual_moment_limit: 0.125 # default 4 N is 16 times a follower's share of the slab's weight)
