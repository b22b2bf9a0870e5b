# DQN as dqn-tuned.yaml, trained to 1,500 episodes and kept at its best: every 25 episodes the
# greedy policy is evaluated on 300 episodes at Gymnasium's 200-step limit, and the job keeps the
# agent of its best evaluation (eval_keep_best), not its last. DQN's greedy policy swings by 10
# to 40 points between evaluations late in a run; the last agent is a draw of that swing.
# Trained with 20 seeds no search or choice used (7001-7020), its agents on 100 unseen starts
# each: median -100.37 [-101.99, -99.91], against the rl-baselines3-zoo's -100.85 and
# dqn-tuned.yaml's -106.17 (deploy/heldout/check.sh; docs/paper.md, "On seeds no search saw").
name: dqn-robust
algorithm: dqn
episodes: 1500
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
  eval_every: 25
  eval_episodes: 300
  eval_keep_best: true
