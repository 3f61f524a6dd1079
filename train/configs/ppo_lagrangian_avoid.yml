# PPO-Lagrangian on CoopManipAvoid-v0: ppo_avoid.yml's PPO, reward and step budget, trained on
# r - lambda c with the step's cost (info["cost"]: the object's centre inside the obstacle, a torn
# grasp); lambda rises while the episodes' mean cost is over the limit (coopenv.lab.train_leader's
# LagrangeMultiplier). No expert: the reward and the cost alone.
base: ppo_avoid.yml
lagrangian:
  cost_limit: 0.0        # no step inside the obstacle (the formula's G(norm(p - c) >= r))
  multiplier_lr: 0.002   # lambda's step per unit of mean episode cost over the limit, after each rollout
  multiplier_init: 0.0   # start as plain PPO
