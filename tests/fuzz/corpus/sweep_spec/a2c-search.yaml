# A TPE search over A2C's parameters for the mean-action policy's score at Gymnasium's 999-step
# limit (10 evaluation episodes every 100 training episodes), under successive halving (rungs at
# 166 and 500 episodes): 64 configurations x 2 seeds in batches of 8, 1,500 episodes a run.
# Inputs scaled, actions squashed by tanh (tanh_actions), both learning rates falling linearly
# over the run (lr_schedule: linear). Its best configuration, evaluated on 5 other seeds, is
# a2c-tuned.yaml. See docs/search.md.
name: a2c-search
algorithm: a2c
method: tpe
count: 64
seed: 4
episodes: 1500
max_steps: 999
seeds: [1, 2]
parameters:
  actor_lr: {log_uniform: [0.000005, 0.0005]}
  critic_lr: {log_uniform: [0.0003, 0.01]}
  gamma: {uniform: [0.999, 0.99999]}
  entropy: {uniform: [0.0, 0.3]}
  max_std: {uniform: [0.5, 3.0]}
  actor_hidden: {choice: [[40, 40], [64, 64], [128, 128]]}
  critic_hidden: {choice: [[64, 64], [128, 128]]}
  lr_schedule: linear
  scale_inputs: true
  tanh_actions: true
  eval_every: 100
  eval_episodes: 10
tpe: {batch: 8, metric: eval}
scheduler: {type: successive_halving, metric: eval, min_episodes: 166}
