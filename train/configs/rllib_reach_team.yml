# The whole team learned (--roles follower leader's default): rllib_reach_follower.yml's followers and
# rllib_reach_leader.yml's leader, the leader agent held still for the first 0.6 s as the PPC leader holds
# itself, pushing with a force alone, and a cost on its effort, squeeze and the motion it leaves for the release.
base: rllib_reach_follower.yml
env_kwargs:
  leader_start_delay: 0.6      # leader agents held at zero meanwhile: the followers learn the weight at rest
  leader_action: force         # the leader agent pushes with a force alone, no moment (EnvConfig.leader_action)
  leader_role:                 # the learned leader's cost (coopenv.envs.LeaderRoleConfig): effort over 64 N,
    weight: 0.03               # the team's internal force over 10 N, object speed over 5 mm/s while idle
