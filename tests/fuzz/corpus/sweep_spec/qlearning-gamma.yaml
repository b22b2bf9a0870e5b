# Paper section 6.2: the discount rate, with alpha 0.25 (the best of section 6.1).
name: qlearning-gamma
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: 0.25
  gamma: [0.1, 0.25, 0.5, 0.75, 0.99, 1.0]
  epsilon: 0.5
  epsilon_decay: 0.002
  epsilon_min: 0.01
  bins: 25
