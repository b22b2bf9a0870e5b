name: q
algorithm: qlearning
episodes: 10
parameters: &p
  alpha: [0.1, 0.2]
