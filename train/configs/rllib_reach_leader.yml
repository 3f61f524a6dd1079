# A learned leader beside the paper's followers (--roles leader's default): rllib_reach.yml with what the
# SB3 leaders have and RLlib's PPO lacks by default.
base: rllib_reach.yml
observation_filter:            # RLlib's MeanStdFilter connector: each agent's observation standardised by
  clip: 10.0                   # running statistics (saved in the checkpoint, applied by load_policies)
log_std_init: -1.0             # a free log std started here: std 0.37 of an action unit (RLlib's default 1.0)
