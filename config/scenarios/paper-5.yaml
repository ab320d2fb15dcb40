# Section III / Fig. 4: five vehicles of Table 2 with Table 3's Ts, plant step and r.
# Followers start at 10 m/s on their desired spacing h_i*10 + r_i, except vehicle 1, which
# starts 9.5 + r_1 behind a leader driving at 9 m/s. All commands are zero before t = 0.
name: paper-5
description: Paper Fig. 4 - leader at 9 m/s, followers at 10 m/s, s_1(0) = 9.5 + r
duration: 30.0
plant_step: 0.001
leader:
  tau: 0.067
  delay: 0.15
  speed: 9.0
  profile:
    kind: constant
followers:
  - {config: ../vehicle1.yaml, speed: 10.0, spacing: 19.5}
  - {config: ../vehicle2.yaml, speed: 10.0}
  - {config: ../vehicle3.yaml, speed: 10.0}
  - {config: ../vehicle4.yaml, speed: 10.0}
noise: {seed: 0, spacing: 0.0, speed: 0.0, accel: 0.0, v2v: 0.0}
driver:
  engage: 0.0
  brake: null
