name: o
algorithm: qlearning
episodes: 100
method: nsga2
count: 8
nsga2: {population: 4}
objectives: [{metric: reward}, {metric: env_steps}, {metric: eval, over_seeds: min}]
parameters:
  alpha: {uniform: [0.1, 0.9]}
  eval_every: 10
