# A2C on MountainCarContinuous-v0 with the schedule population-based training found: the line of
# the best member of deploy/sweeps/a2c-pbt-search.yaml (search seed 1, its job 40), written by
# mcsweep replay, trained here with five seeds neither the search nor its scoring saw. Its five
# agents, evaluated on seeds 1000-1019 (100 mean-action episodes each, Gymnasium's 999-step
# limit): 97.4 [97.3, 97.4], median 97.3, against a2c-tuned.yaml's 94.3 and the
# rl-baselines3-zoo's SAC at 94.7. What it does differently: a small entropy bonus that falls,
# the policy's max_std narrowed from 2.6 to 0.6 over the run, and a critic learning rate an order
# of magnitude above a2c-tuned's. See docs/pbt.md, "Measured".
name: a2c-pbt
algorithm: a2c
episodes: 1500
max_steps: 999
seeds: [101, 102, 103, 104, 105]
parameters:
  actor_hidden: [64,64]
  actor_lr: {schedule: {0: 3.300109958228751e-05, 300: 3.960131949874501e-05, 700: 4.752158339849401e-05, 900: 5.702590007819281e-05, 1300: 6.843108009383137e-05, 1400: 5.4744864075065096e-05}}
  clip_actions: false
  critic_hidden: [128,128]
  critic_lr: {schedule: {0: 0.003935252601149841, 300: 0.004722303121379809, 700: 0.0037778424971038472, 900: 0.004533410996524616, 1300: 0.005440093195829539, 1400: 0.0065281118349954466}}
  entropy: {schedule: {0: 0.0061752295540670405, 300: 0.0049401836432536326, 700: 0.0059282203719043585, 900: 0.004742576297523487, 1300: 0.0037940610380187896, 1400: 0.003035248830415032}}
  eval_episodes: 10
  eval_every: 100
  gamma: {schedule: {0: 0.9998908687517414, 300: 0.99999}}
  lr_schedule: "linear"
  max_std: {schedule: {0: 2.5874581962724448, 300: 2.563304463496793, 700: 1.7938174640753586, 900: 0.7293819687973891, 1300: 0.5835055750379113, 1400: 0.7002066900454936}}
  scale_inputs: true
  tanh_actions: true
