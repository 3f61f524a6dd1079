# PPO on CoopManipMix-v0 (each seed one of reach, sequence, avoid, either and until), on the formula-generic observation.
# The reach config's hyperparameters and step budget, with each conjunct's loss charged when it happens.
env_id: CoopManipMix-v0
wrapper: predicates   # coopenv.envs.wrappers.PredicateObservation: the predicate block, no funnel target
env_kwargs:
  conjunct_potential: 1.0  # shaping by the sum of the conjuncts' held robustness (coopenv.stl.shaping) ...
  potential_discount: 1.0  # ... undiscounted, kept at the end: a bonus on every conjunct's final robustness
n_timesteps: 550000   # the run's env steps (--timesteps overrides)
sampling:             # train/sampling.py: each worker runs the policy itself and collects whole segments
  envs_per_worker: 1
  overlap: true
policy: MlpPolicy
n_steps: 512          # per environment; rollout = n_steps x n_envs
batch_size: 256
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
learning_rate: 3.0e-4
clip_range: 0.2
ent_coef: 0.0
max_grad_norm: 0.5
policy_kwargs:
  net_arch: [128, 128]
  log_std_init: -1.0
normalize:            # VecNormalize, saved with the model
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
