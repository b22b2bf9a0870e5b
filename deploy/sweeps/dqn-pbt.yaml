# DQN as population-based training found it (deploy/sweeps/dqn-pbt-search.yaml, search seed 1:
# 32 members x 2 seeds, 12.9 million env steps): the line of its best member, its learning rate
# and gamma changing at episodes 500 and 700, written by mcsweep replay. Trained from scratch with
# its own seed it gives that member's agent bit for bit, which scores -99.1 over 100 greedy
# episodes on each of seeds 1000-1019 (mcsweep evaluate), past the rl-baselines3-zoo's -100.85
# and dqn-tuned.yaml's best agent (-100.1). The schedule is this seed's: trained with seeds
# 101-105 it scores -113.4 (dqn-tuned.yaml: -106.7). See docs/pbt.md, "Measured".
name: dqn-pbt
algorithm: dqn
episodes: 800
max_steps: 1000
seeds: [2]
parameters:
  batch_size: 128
  double_dqn: true
  epsilon: 0.9923493584979226
  epsilon_decay: 0.004227821563415593
  epsilon_min: 0.0
  eval_episodes: 20
  eval_every: 100
  exploration_steps: 0
  gamma: {schedule: {0: 0.985976826876192, 500: 0.98}}
  gradient_steps: 1
  hidden: [128,128]
  learning_starts: 0
  loss: "mse"
  lr: {schedule: {0: 0.00036896276072014846, 500: 0.0002951702085761188, 700: 0.00035420425029134256}}
  lr_schedule: "constant"
  max_grad_norm: 0.0
  replay_size: 20000
  scale_inputs: true
  target_update: 200
  train_every: 1
