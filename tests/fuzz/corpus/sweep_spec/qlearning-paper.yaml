# The paper's Q-learning experiments (sections 5, 6.1, 6.2) as one grid: its baseline
# (alpha 0.5, gamma 0.8), its alpha sweep (row gamma 0.8) and its gamma sweep (column alpha 0.25)
# all lie on this alpha x gamma grid, with three seeds each.
name: qlearning-paper
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: [0.01, 0.25, 0.5, 0.75, 1.0]
  gamma: [0.1, 0.25, 0.5, 0.75, 0.8, 0.99, 1.0]
  epsilon: 0.5
  epsilon_decay: 0.002
  epsilon_min: 0.01
  bins: 25
