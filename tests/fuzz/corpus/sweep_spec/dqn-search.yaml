# A TPE search over DQN's parameters for the greedy policy's score at Gymnasium's 200-step limit
# (20 evaluation episodes every 100 training episodes), under successive halving (rungs at 100
# and 300 episodes): 48 configurations x 2 seeds in batches of 8, 800 episodes of up to 1,000
# steps a run. Its best configuration, evaluated on 5 other seeds, is dqn-tuned.yaml. See
# docs/search.md.
name: dqn-search
algorithm: dqn
method: tpe
count: 48
seed: 2
episodes: 800
max_steps: 1000
seeds: [1, 2]
parameters:
  lr: {log_uniform: [0.0001, 0.01]}
  lr_schedule: {choice: [constant, linear]}
  scale_inputs: {choice: [true, false]}
  gamma: {uniform: [0.98, 0.999]}
  hidden: {choice: [[24, 48], [64, 64], [128, 128]]}
  batch_size: {choice: [64, 128]}
  target_update: {choice: [0, 200, 1000]}
  double_dqn: {choice: [true, false]}
  loss: {choice: [mse, huber]}
  epsilon: {uniform: [0.3, 1.0]}
  epsilon_decay: {log_uniform: [0.002, 0.05]}
  epsilon_min: {choice: [0.0, 0.01]}
  eval_every: 100
  eval_episodes: 20
tpe: {batch: 8, metric: eval, startup: 16}
scheduler: {type: successive_halving, metric: eval, min_episodes: 100}
