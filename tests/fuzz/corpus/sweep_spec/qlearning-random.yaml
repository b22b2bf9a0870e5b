# Random search over Q-learning: 40 configurations sampled from this file's seed, 2 seeds each.
name: qlearning-random
algorithm: qlearning
method: random
count: 40
seed: 7
episodes: 3000
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.01, 1.0]}
  gamma: {uniform: [0.9, 1.0]}
  epsilon: {choice: [0.1, 0.25, 0.5]}
  bins: {uniform: [15, 40]}
