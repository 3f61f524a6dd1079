# PPO on CoopManip-v0 (the paper's 350 s task): the PPO block of base_sb3_ppo.yml, longer rollouts.
base: base_sb3_ppo.yml
env_id: CoopManip-v0
n_steps: 1024          # per environment; rollout = n_steps x n_envs
