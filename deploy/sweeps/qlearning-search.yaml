# A TPE search over tabular Q-learning's parameters, judged by greedy evaluation (20 episodes
# at Gymnasium's 200-step limit every 1,000 training episodes), under successive halving:
# 96 configurations x 2 seeds in batches of 8. See docs/search.md.
name: qlearning-search
algorithm: qlearning
method: tpe
count: 96
seed: 1
episodes: 10000
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.02, 1.0]}
  gamma: {uniform: [0.95, 1.0]}
  epsilon: {uniform: [0.0, 1.0]}
  epsilon_decay: {log_uniform: [0.00005, 0.01]}
  epsilon_min: {choice: [0.0, 0.01]}
  bins: {uniform: [10, 60]}
  max_steps: {choice: [200, 1000, 25000]}
  eval_every: 1000
  eval_episodes: 20
tpe: {batch: 8, metric: eval}
scheduler: {type: successive_halving, metric: eval, min_episodes: 1000}
