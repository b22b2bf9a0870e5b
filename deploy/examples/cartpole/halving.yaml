# CartPole-v1 with a trainer of one's own (cartpole.py, Python and numpy), the jobs cut by
# successive halving: a third of each rung's configurations go on, scored by their mean reward.
# Run it (from the repository's root):
#   mcsweep run deploy/examples/cartpole/halving.yaml \
#     --program cartpole="/usr/bin/python3 $PWD/deploy/examples/cartpole/cartpole.py"
name: cartpole-halving
algorithm: program
program: cartpole
episodes: 900
seeds: [1, 2]
timeout: 60
parameters:
  lr: [0.003, 0.01, 0.02, 0.05]
  gamma: [0.99, 0.999]
scheduler:
  type: successive_halving
  eta: 3
