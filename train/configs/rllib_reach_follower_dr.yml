# Learned followers fine-tuned with every perturbation randomised (domain randomisation): rllib_reach_follower.yml
# with each episode's levels drawn between 0 and the values below (PerturbationConfig.randomize_levels), the
# levels of the domain-randomised leader (train/reference/dagger_reach_dr2): each at or just below where PPC's
# reach suite breaks. Start it from the trained followers:
#   python train/train_multiagent.py --roles follower --config train/configs/rllib_reach_follower_dr.yml \
#     --init-followers train/reference/rllib_followers --out runs/rllib_followers_dr
base: rllib_reach_follower.yml
env_kwargs:
  perturbation:
    randomize_levels: true
    slab_force: 12.0           # N, redrawn every slab_force_period (2 s) in a random direction
    slab_torque: 16.0          # N m
    obs_noise: 0.032           # m and m/s
    obs_delay: 8               # control steps (0.4 s)
    action_delay: 8            # control steps
    mass_range: [0.05, 0.29]   # kg: the paper's slab to the team's capacity
    com_offset: 0.15           # m
    base_friction: 0.015       # the bases' floor friction coefficient
env_runners:
  sample_timeout_s: 600.0      # a perturbed batch on a loaded machine can take minutes (RLlib's default 60 s)
training:
  lr: 0.0001                   # a third of the base run's: a fine-tune, not a new policy
