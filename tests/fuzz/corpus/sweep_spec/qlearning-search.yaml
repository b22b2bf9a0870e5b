# A TPE search over tabular Q-learning's parameters for the greedy policy's score at Gymnasium's
# 200-step limit (20 evaluation episodes every 20,000 training episodes), under successive
# halving (rungs at 22,222 and 66,666 episodes): 64 configurations x 2 seeds in batches of 8.
# Its best configuration, evaluated on 5 other seeds, is qlearning-tuned.yaml. See
# docs/search.md.
name: qlearning-search
algorithm: qlearning
method: tpe
count: 64
seed: 1
episodes: 200000
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.01, 0.5]}
  gamma: {uniform: [0.98, 1.0]}
  epsilon: {uniform: [0.5, 1.0]}
  epsilon_decay: {log_uniform: [0.00001, 0.001]}
  epsilon_min: {choice: [0.0, 0.01]}
  bins: {uniform: [20, 80]}
  max_steps: {choice: [200, 1000]}
  eval_every: 20000
  eval_episodes: 20
tpe: {batch: 8, metric: eval}
scheduler: {type: successive_halving, metric: eval, min_episodes: 20000}
