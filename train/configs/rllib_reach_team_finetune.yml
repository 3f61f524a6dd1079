# Raw-wrench followers cloned from the paper's, then trained by PPO on their own reward beside a frozen learned
# leader: --roles follower leader with --init-followers (a clone's folder) and --init-leader (a finished
# rllib_reach_team_cloned.yml run's checkpoints/best). The env is rllib_reach_team_cloned.yml's, so that leader
# sees what it learned on; the followers' actor is held while their critic learns the clone's returns
# (critic_warmup), then fine-tuned at a tenth of the step size.
base: rllib_reach_team_cloned.yml
unset: [log_std_init.leader]   # the leader keeps its checkpoint's
training:
  lr:                          # piecewise-linear in env steps (RLlib's schedule): the critic warms up at the
    - [0, 3.0e-4]              # team's step size, then the released actor is fine-tuned at a tenth; RLlib sets
    - [36000, 3.0e-4]          # an update's lr from the env steps sampled before it, so the drop ends at the
    - [40000, 3.0e-5]          # warm-up's 40k (train_multiagent.iteration_lr)
env_runners:
  num_envs_per_env_runner: 1
log_std_init:                  # the followers' free log std started here
  follower: -3.0               # std 0.05 of an action unit (0.8 N): PPO's exploration around the clone
frozen_roles: [leader]         # the leader acts as --init-leader started it, never trained
critic_warmup:                 # training iterations in which a role's critic learns and its actor is held
  follower: 10                 # 40k env steps, the lr schedule's warm-up
