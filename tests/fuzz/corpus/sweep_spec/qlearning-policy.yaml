# Paper section 6.3, figure 6: random, greedy and epsilon-greedy behaviour, alpha 0.25, gamma 1.
name: qlearning-policy
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: 0.25
  gamma: 1.0
  epsilon: 0.5
  policy: [random, greedy, epsilon_greedy]
