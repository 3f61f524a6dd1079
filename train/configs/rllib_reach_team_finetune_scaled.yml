# rllib_reach_team_finetune.yml with the followers' action unit scaled to what they use: an action of 1 is 1 N
# and 0.25 N m (16 N and 2 N m elsewhere), so an update of their actor moves 16 times fewer newtons. The clone
# is made with this file (coopenv clone-followers --config), so it is fitted in these units.
base: rllib_reach_team_finetune.yml
env_kwargs:
  follower_force_limit: 1.0    # the force an action of 1 means (N); the paper's followers use < 0.5 N here
  follower_moment_limit: 0.25  # the moment (N m); theirs < 0.15 N m
