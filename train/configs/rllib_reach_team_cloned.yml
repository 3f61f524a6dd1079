# The committed no-analytic-team run: rllib_reach_team_wrench.yml's env, the followers a clone of the paper's
# (coopenv clone-followers with this file, then coopenv train-team --init-followers) that acts frozen while
# the leader learns beside it.
base: rllib_reach_team_wrench.yml
env_runners:
  num_envs_per_env_runner: 2   # two envs a runner, one forward pass for both
log_std_init:
  follower: -4.0               # std 0.018 of an action unit (0.3 N): the frozen clone samples near its mean
frozen_roles: [follower]       # learned roles that act as --init-followers started them, never trained
