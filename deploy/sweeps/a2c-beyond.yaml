# Beyond the paper: A2C with inputs scaled to about [-1, 1] and an entropy bonus, which keeps
# the policy exploring until it finds the goal instead of settling on doing nothing.
name: a2c-beyond
algorithm: a2c
episodes: 1000
max_steps: 1000
seeds: [1, 2, 3]
parameters:
  actor_lr: 1.0e-4
  critic_lr: 5.0e-3
  scale_inputs: true
  entropy: 0.1
