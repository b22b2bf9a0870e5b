name: q
algorithm: qlearning
episodes: 10
parameters: &p
  alpha: *p
