# Random search over Q-learning's four learning parameters: 300 configurations sampled from this
# file's seed, 3 seeds each (900 jobs), pruned by successive halving: every configuration gets
# 222 episodes, the best third 666 and the best ninth all 2,000. A first rung this late because
# epsilon and its decay are sampled: the configurations that explore longest score worst early
# and best at the end. Without the scheduler section it is the full random search (see
# docs/schedulers.md for both measured).
name: qlearning-random-300
algorithm: qlearning
method: random
count: 300
seed: 12
episodes: 2000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: {log_uniform: [0.01, 1.0]}
  gamma: {uniform: [0.5, 1.0]}
  epsilon: {uniform: [0.05, 1.0]}
  epsilon_decay: {log_uniform: [0.0001, 0.01]}
  epsilon_min: 0.01
  bins: 25
scheduler:
  type: successive_halving
  eta: 3
  min_episodes: 222
