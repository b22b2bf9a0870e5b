# A TPE search over DQN's parameters around dqn-tuned.yaml's, scored for robustness: each
# configuration trains on 4 seeds and scores by its second-worst (quantile(0.25) of the greedy
# policy's evaluation, 50 episodes at Gymnasium's 200-step limit every 50 training episodes),
# under successive halving. 48 configurations x 4 seeds, 1,000 episodes of up to 1,000 steps a
# run. Its seeds (11-14) are not those the recipe is checked on (docs/paper.md, "On seeds no
# search saw").
name: dqn-robust-search
algorithm: dqn
method: tpe
count: 48
seed: 3
episodes: 1000
max_steps: 1000
seeds: [11, 12, 13, 14]
objective: {metric: eval, over_seeds: quantile(0.25)}
parameters:
  lr: {log_uniform: [0.0005, 0.002]}
  lr_schedule: {choice: [constant, linear]}
  scale_inputs: true
  gamma: {uniform: [0.99, 0.999]}
  hidden: [64, 64]
  batch_size: 128
  target_update: {choice: [100, 200, 500]}
  double_dqn: true
  loss: {choice: [mse, huber]}
  epsilon: {uniform: [0.6, 1.0]}
  epsilon_decay: {log_uniform: [0.015, 0.05]}
  epsilon_min: {choice: [0.0, 0.01]}
  eval_every: 50
  eval_episodes: 50
  eval_keep_best: true
tpe: {batch: 8, startup: 16}
scheduler: {type: successive_halving, min_episodes: 200}
