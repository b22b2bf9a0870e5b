# DQN as dqn-search.yaml found it (its best configuration of 48), evaluated on 5 seeds the
# search never saw: after 800 training episodes, 100 greedy episodes at Gymnasium's 200-step
# limit (eval_reward of the last episode). See docs/paper.md, "Tuned by mcsweep's own search" for
# the results seed by seed.
name: dqn-tuned
algorithm: dqn
episodes: 800
max_steps: 1000
seeds: [101, 102, 103, 104, 105]
parameters:
  lr: 0.0010107885182674236
  gamma: 0.9958144018537982
  hidden: [64, 64]
  batch_size: 128
  target_update: 200
  double_dqn: true
  loss: mse
  scale_inputs: true
  epsilon: 0.84992150927628
  epsilon_decay: 0.025363732416397358
  epsilon_min: 0.01
  eval_every: 800
  eval_episodes: 100
