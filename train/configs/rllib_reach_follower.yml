# Learned followers beside the PPC leader (--roles follower's default): rllib_reach.yml with the followers
# acting on the law's damping (a variable impedance, passive whatever the policy does) instead of a residual
# wrench, the leader's observation filter and initial noise, and the rest term's unit tied to the release
# target (5 cm in 20 s is 2.5 mm/s).
base: rllib_reach_leader.yml
unset: [env_kwargs.residual_force_limit, env_kwargs.residual_moment_limit]  # no residual wrench
env_kwargs:
  follower_role:
    rest_speed: 0.005          # the object's speed (m/s) that costs one unit while the leader is idle
  follower_action: damping     # a follower's action scales the law's K_v by damping_range ** a
  damping_range: 4.0           # (EnvConfig.follower_action): K_v / 4 .. 4 K_v, the zero action the paper's
