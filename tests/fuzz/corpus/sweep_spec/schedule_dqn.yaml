name: sched
algorithm: dqn
episodes: 300
parameters:
  lr: {schedule: {0: 0.001, 100: 0.0005, 200: 0.00025}}
  gamma: [0.9, 0.99]
