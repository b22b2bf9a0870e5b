# Paper section 6.1: the learning rate.
name: qlearning-alpha
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: [0.01, 0.25, 0.5, 0.75, 1.0]
  gamma: 0.8
  epsilon: 0.5
  epsilon_decay: 0.002
  epsilon_min: 0.01
  bins: 25
