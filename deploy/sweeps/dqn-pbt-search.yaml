# Population-based training of DQN against dqn-search.yaml (the TPE search dqn-tuned.yaml came
# from): 32 members x 2 seeds, 800 episodes of up to 1,000 steps a run, the members' starts drawn
# from the search's ranges, a generation every 100 episodes ranked by the greedy policy's score at
# Gymnasium's 200-step limit (20 evaluation episodes). The learning rate, gamma and the floor of
# epsilon mutate; the network, the batch, the target network, the loss and the decay of epsilon
# are drawn once and travel with the state (epsilon has decayed by the first generation, and a
# perturbed start would raise it again). deploy/pbt/compare.sh runs it over several search seeds,
# replays each run's best member and evaluates its schedule on seeds the search never saw. See
# docs/pbt.md.
name: dqn-pbt-search
algorithm: dqn
episodes: 800
max_steps: 1000
seeds: [1, 2]
seed: 1
method: pbt
parameters:
  lr: {log_uniform: [0.0001, 0.01]}
  lr_schedule: {choice: [constant, linear]}
  scale_inputs: true
  gamma: {uniform: [0.98, 0.999]}
  hidden: {choice: [[64, 64], [128, 128]]}
  batch_size: {choice: [64, 128]}
  target_update: {choice: [200, 1000]}
  double_dqn: true
  loss: {choice: [mse, huber]}
  epsilon: {uniform: [0.3, 1.0]}
  epsilon_decay: {log_uniform: [0.002, 0.05]}
  epsilon_min: {choice: [0.0, 0.01]}
  eval_every: 100
  eval_episodes: 20
pbt:
  population: 32
  interval: 100
  metric: eval
  window: 100
  mutations:
    lr: {log_uniform: [0.0001, 0.01]}
    gamma: {uniform: [0.98, 0.999]}
    epsilon_min: {choice: [0.0, 0.01]}
