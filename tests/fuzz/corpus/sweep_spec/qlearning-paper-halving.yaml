# The main job (qlearning-paper.yaml) under successive halving: all 35 configurations x 3 seeds
# run 555 episodes, the best third (by the mean over their seeds of the last 100 episodes'
# reward) go on to 1,666, the best ninth run all 5,000. Deterministic: the same jobs stop at the
# same episodes whatever the number of workers. See docs/schedulers.md for what it saves.
name: qlearning-paper-halving
algorithm: qlearning
episodes: 5000
max_steps: 25000
seeds: [1, 2, 3]
parameters:
  alpha: [0.01, 0.25, 0.5, 0.75, 1.0]
  gamma: [0.1, 0.25, 0.5, 0.75, 0.8, 0.99, 1.0]
  epsilon: 0.5
  epsilon_decay: 0.002
  epsilon_min: 0.01
  bins: 25
scheduler:
  type: successive_halving
  eta: 3
  min_episodes: 500
