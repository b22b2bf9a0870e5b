name: o
algorithm: qlearning
episodes: 100
seeds: [1, 2]
objective: {metric: steps, mode: min, window: 20, over_seeds: quantile(0.25)}
scheduler: {type: median, metric: steps}
parameters:
  alpha: [0.1, 0.5]
