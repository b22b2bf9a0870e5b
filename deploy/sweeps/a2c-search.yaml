# A TPE search over A2C's parameters for the mean-action policy's score at Gymnasium's 999-step
# limit (10 evaluation episodes every 50 training episodes), under successive halving (rungs at
# 66 and 200 episodes): 48 configurations x 2 seeds in batches of 8. Inputs scaled, actions
# squashed by tanh, a 64-64 critic (as good as the paper's 400-400 in earlier searches, at a
# fraction of the cost). Its best configuration, evaluated on 5 other seeds, is a2c-tuned.yaml.
name: a2c-search
algorithm: a2c
method: tpe
count: 48
seed: 3
episodes: 600
max_steps: 999
seeds: [1, 2]
parameters:
  actor_lr: {log_uniform: [0.00001, 0.001]}
  critic_lr: {log_uniform: [0.0001, 0.01]}
  gamma: {uniform: [0.998, 0.99999]}
  entropy: {uniform: [0.0, 0.2]}
  max_std: {uniform: [0.2, 1.5]}
  actor_hidden: {choice: [[40, 40], [64, 64]]}
  lr_schedule: {choice: [constant, linear]}
  critic_hidden: [64, 64]
  scale_inputs: true
  tanh_actions: true
  eval_every: 50
  eval_episodes: 10
tpe: {batch: 8, metric: eval}
scheduler: {type: successive_halving, metric: eval, min_episodes: 66}
