# Paper section 6.3, figure 5: the initial exploration rate, with alpha 0.25 and gamma 1.
name: qlearning-epsilon
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: 0.25
  gamma: 1.0
  epsilon: [0.25, 0.5, 0.75, 1.0]
  epsilon_decay: 0.002
  epsilon_min: 0.01
