# Population-based training of A2C against a2c-search.yaml (the TPE search a2c-tuned.yaml came
# from) at a like budget of environment steps: 24 members x 2 seeds, 1,500 episodes a run, the
# members' starts drawn from the search's ranges, a generation every 100 episodes ranked by the
# mean-action policy's evaluation (10 episodes at Gymnasium's 999-step limit). The learning rates,
# gamma, the entropy bonus and max_std mutate; the networks are drawn once and travel with the
# state. deploy/pbt/compare.sh runs it over several search seeds, replays each run's best member
# and evaluates its schedule on seeds the search never saw. See docs/pbt.md.
name: a2c-pbt-search
algorithm: a2c
episodes: 1500
max_steps: 999
seeds: [1, 2]
seed: 1
method: pbt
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
