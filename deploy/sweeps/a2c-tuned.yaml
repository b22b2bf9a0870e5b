# A2C as a2c-search.yaml found it (its best configuration of 48), evaluated on 5 seeds the
# search never saw: after 600 training episodes, 100 mean-action episodes at Gymnasium's 999-step
# limit (eval_reward of the last episode). Squashed actions (tanh_actions) and gamma near 1 are
# what set it apart from a2c-beyond.yaml. See the README's "Tuned by mcsweep's own search" for
# the results seed by seed.
name: a2c-tuned
algorithm: a2c
episodes: 600
max_steps: 999
seeds: [101, 102, 103, 104, 105]
parameters:
  actor_lr: 2.084356439818659e-05
  critic_lr: 0.002151215276041599
  gamma: 0.9993948860165356
  entropy: 0.1601269928281275
  max_std: 1.4963163975930995
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  scale_inputs: true
  tanh_actions: true
  eval_every: 600
  eval_episodes: 100
