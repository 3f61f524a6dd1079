# The whole team learned with no analytic controller anywhere: rllib_reach_team.yml with each follower's
# action its raw end-effector wrench over the 16 N / 2 N m limits instead of a damping on the paper's law. No
# adaptive law runs inside: the follower policy must carry its share of the weight (0.25 N of the 0.05 kg
# slab: 0.015 of an action unit) and bring the slab to rest, from an observation without the weight.
base: rllib_reach_team.yml
unset: [env_kwargs.damping_range]
env_kwargs:
  follower_action: wrench      # a follower's action is its raw wrench (EnvConfig.follower_action)
log_std_init:                  # a free log std per role started here (RLlib's default 0: std 1.0)
  follower: -2.0               # std 0.14 of an action unit: 2.2 N (the leader's 0.37 would shake the slab with 6 N)
  leader: -1.0                 # std 0.37, as rllib_reach_team.yml
