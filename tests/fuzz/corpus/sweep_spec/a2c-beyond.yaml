# Beyond the paper: our best A2C setting. Inputs scaled to about [-1, 1] and an entropy bonus keep
# the policy exploring until it finds the goal instead of settling on doing nothing; sampled
# actions clipped to the force range stop noise from paying energy for force the car cannot use;
# and, clipped, the standard deviation is held at 1 or below, which the entropy bonus would
# otherwise widen until every action is a random full push. Nine seeds, about 3 minutes on two
# cores; docs/paper.md gives what it measured.
name: a2c-beyond
algorithm: a2c
episodes: 1000
max_steps: 1000
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9]
parameters:
  actor_lr: 1.0e-4
  critic_lr: 5.0e-3
  scale_inputs: true
  entropy: 0.1
  clip_actions: true
  max_std: 1.0
  eval_every: 100
