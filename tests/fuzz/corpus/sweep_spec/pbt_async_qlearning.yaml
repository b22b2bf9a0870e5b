name: q-pbt-async
algorithm: qlearning
episodes: 300
max_steps: 2000
seeds: [1, 2]
seed: 3
method: pbt
parameters:
  alpha: {uniform: [0.05, 0.9]}
  gamma: [0.9, 0.95, 0.99]
pbt:
  population: 4
  synchronous: false
  interval: 100
  window: 20
  mutations:
    alpha: {uniform: [0.05, 0.9]}
    gamma: [0.9, 0.95, 0.99]
