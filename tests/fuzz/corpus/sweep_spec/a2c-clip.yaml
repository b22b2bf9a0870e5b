# Beyond the paper: how often the a2c-beyond setting works, over nine seeds, and whether clipping
# sampled actions to the force range (no energy paid for force the car cannot use) helps.
# 18 runs, about 15 minutes on two cores; docs/paper.md gives what it measured.
name: a2c-clip
algorithm: a2c
episodes: 1000
max_steps: 1000
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9]
parameters:
  actor_lr: 1.0e-4
  critic_lr: 5.0e-3
  scale_inputs: true
  entropy: 0.1
  clip_actions: [false, true]
  eval_every: 100
