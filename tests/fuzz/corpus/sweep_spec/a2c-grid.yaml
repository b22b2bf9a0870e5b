# Paper section 7.2, table 4, figures 8 and 9: A2C's actor and critic learning rates.
name: a2c-grid
algorithm: a2c
episodes: 1000
max_steps: 1000
seeds: [1, 2, 3]
parameters:
  actor_lr: [1.0e-4, 5.0e-5, 1.0e-5]
  critic_lr: [5.0e-3, 8.0e-4, 5.6e-4]
  gamma: 0.99
