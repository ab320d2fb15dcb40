# Section IV: vehicle 0 leads, vehicle 1 follows with the predictor-based law. Both start at
# standstill on the desired standstill spacing r; the leader is driven to a 3 m/s cruise, then
# receives +/-1.5 m/s^2 acceleration steps.
name: experiment-2
description: Paper Sec. IV - standstill, leader to 3 m/s, then +/-1.5 m/s^2 steps
duration: 55.0
plant_step: 0.001
leader:
  tau: 0.067
  delay: 0.15
  speed: 0.0
  profile:
    kind: segments
    segments:
      - {duration: 2.0, accel: 0.0}    # standstill
      - {duration: 3.0, accel: 1.0}    # to 3 m/s
      - {duration: 10.0, accel: 0.0}   # cruise
      - {duration: 1.0, accel: 1.5}    # step up to 4.5 m/s
      - {duration: 8.0, accel: 0.0}
      - {duration: 1.0, accel: -1.5}   # back to 3 m/s
      - {duration: 8.0, accel: 0.0}
      - {duration: 1.0, accel: -1.5}   # down to 1.5 m/s
      - {duration: 8.0, accel: 0.0}
      - {duration: 1.0, accel: 1.5}    # back to 3 m/s
      - {duration: 12.0, accel: 0.0}
followers:
  - {config: ../vehicle1.yaml, speed: 0.0}
noise: {seed: 0, spacing: 0.0, speed: 0.0, accel: 0.0, v2v: 0.0}
driver:
  engage: 0.0
  brake: null
