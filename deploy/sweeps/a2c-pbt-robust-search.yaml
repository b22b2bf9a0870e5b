# Population-based training of A2C as a2c-pbt-search.yaml, scored for robustness: each member
# trains on 4 seeds and ranks at a generation by its second-worst (quantile(0.25) of the
# mean-action policy's evaluation). 24 members x 4 seeds, 1,500 episodes a run. Its seeds
# (11-14) are not those the recipe is checked on (docs/paper.md, "On seeds no search saw").
name: a2c-pbt-robust-search
algorithm: a2c
episodes: 1500
max_steps: 999
seeds: [11, 12, 13, 14]
seed: 1
method: pbt
objective: {metric: eval, over_seeds: quantile(0.25)}
parameters:
  actor_lr: {log_uniform: [0.000005, 0.0005]}
  critic_lr: {log_uniform: [0.0003, 0.01]}
  gamma: {uniform: [0.999, 0.99999]}
  entropy: {uniform: [0.0, 0.3]}
  max_std: {uniform: [0.5, 3.0]}
  actor_hidden: {choice: [[40, 40], [64, 64]]}
  critic_hidden: [128, 128]
  lr_schedule: linear
  scale_inputs: true
  tanh_actions: true
  eval_every: 100
  eval_episodes: 10
pbt:
  population: 24
  interval: 100
  metric: eval
  window: 100
  mutations:
    actor_lr: {log_uniform: [0.000005, 0.0005]}
    critic_lr: {log_uniform: [0.0003, 0.01]}
    gamma: {uniform: [0.999, 0.99999]}
    entropy: {uniform: [0.0, 0.3]}
    max_std: {uniform: [0.5, 3.0]}
