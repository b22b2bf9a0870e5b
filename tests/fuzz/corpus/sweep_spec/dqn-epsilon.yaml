# Paper section 7.1, figure 7: DQN's initial exploration rate.
name: dqn-epsilon
algorithm: dqn
episodes: 5000
max_steps: 1000
seeds: [1, 2, 3]
parameters:
  epsilon: [0.25, 0.5, 0.75, 1.0]
