# Paper section 7.1, table 3: the DQN baseline (targets from the same network).
name: dqn-baseline
algorithm: dqn
episodes: 5000
max_steps: 1000
seeds: [1, 2, 3]
parameters:
  lr: 0.001
  gamma: 0.99
  epsilon: 0.5
  epsilon_decay: 0.002
  epsilon_min: 0.01
  hidden: [24, 48]
  batch_size: 120
  replay_size: 20000
