# SAC on CoopManipSequence-v0: the SAC block of base_sb3_sac.yml.
base: base_sb3_sac.yml
env_id: CoopManipSequence-v0
wrapper: target_relative   # coopenv.envs.wrappers: features relative to the active target, float32
