# Tabular Q-learning as qlearning-search.yaml found it (its best configuration of 64), evaluated on
# 5 seeds the search never saw: after 200,000 training episodes, 100 greedy episodes at
# Gymnasium's 200-step limit (eval_reward of the last episode). See docs/paper.md, "Tuned by
# mcsweep's own search" for the results seed by seed.
name: qlearning-tuned
algorithm: qlearning
episodes: 200000
max_steps: 1000
seeds: [101, 102, 103, 104, 105]
parameters:
  alpha: 0.260850007161285
  gamma: 0.9980186804062506
  bins: 74
  epsilon: 0.5190484448317374
  epsilon_decay: 1.1136237036155259e-05
  epsilon_min: 0.0
  eval_every: 200000
  eval_episodes: 100
