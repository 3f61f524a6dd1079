# SAC on CoopManip-v0: the SAC block of base_sb3_sac.yml.
base: base_sb3_sac.yml
env_id: CoopManip-v0
