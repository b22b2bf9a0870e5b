# A2C as a2c-search.yaml found it (its best configuration of 64), evaluated on 5 seeds the
# search never saw: after 1,500 training episodes, 100 mean-action episodes at Gymnasium's
# 999-step limit (eval_reward of the last episode). Squashed actions, gamma near 1 and a
# learning rate that falls to 0 are what set it apart from a2c-beyond.yaml. See docs/paper.md,
# "Tuned by mcsweep's own search" for the results seed by seed.
name: a2c-tuned
algorithm: a2c
episodes: 1500
max_steps: 999
seeds: [101, 102, 103, 104, 105]
parameters:
  actor_lr: 1.0611589880537922e-05
  critic_lr: 0.00031626635939710143
  gamma: 0.9999311325367665
  entropy: 0.08924972558877055
  max_std: 0.6382118667752836
  actor_hidden: [40, 40]
  critic_hidden: [128, 128]
  lr_schedule: linear
  scale_inputs: true
  tanh_actions: true
  eval_every: 1500
  eval_episodes: 100
