# CartPole-v1 with a trainer of one's own (cartpole.py), its learning rate and discount searched
# by TPE: 16 configurations in batches of 4, each batch proposed from the scores of those before.
# Run it (from the repository's root):
#   mcsweep run deploy/examples/cartpole/tpe.yaml \
#     --program cartpole="/usr/bin/python3 $PWD/deploy/examples/cartpole/cartpole.py"
name: cartpole-tpe
algorithm: program
program: cartpole
episodes: 600
seeds: [1, 2]
timeout: 60
method: tpe
count: 16
seed: 7
tpe:
  batch: 4
  startup: 4
parameters:
  lr: {log_uniform: [0.001, 0.1]}
  gamma: {uniform: [0.95, 0.999]}
