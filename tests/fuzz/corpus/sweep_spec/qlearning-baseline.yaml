# Paper section 5, table 1: the Q-learning baseline.
name: qlearning-baseline
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: 0.5
  gamma: 0.8
  epsilon: 0.5
  epsilon_decay: 0.002
  epsilon_min: 0.01
  bins: 25
