# An identification run (cacc identify): the leader drives acceleration steps of random
# size (0.5-1.8 m/s^2) and length (0.3-1.2 s), alternating in sign, around 15 m/s, and each
# follower's controller answers them, which excites its actuator. Vehicle 1's actuator is
# not what its config believes (tau 0.1 s and D 0.35 s; the config says 0.067 s and 0.3 s):
# identified from its log, it must show the vehicle's values, not the config's. Vehicle 2
# is as its config says (tau 0.1 s, D 0.6 s). Further down a platoon each controller passes
# on less of the steps (string stability is that), so the excitation is richest up front.
name: identify
description: Identification - leader steps around 15 m/s; vehicle 1's actuator is tau 0.1 s, D 0.35 s
duration: 45.0
plant_step: 0.001
leader:
  tau: 0.067
  delay: 0.15
  speed: 15.0
  profile:
    kind: segments
    segments:
      - {duration: 3.0, accel: 0.0}
      - {duration: 0.4, accel: 1.1}
      - {duration: 0.8, accel: -0.5}
      - {duration: 0.4, accel: 1.7}
      - {duration: 0.4, accel: -0.7}
      - {duration: 1.2, accel: 1.3}
      - {duration: 0.6, accel: -1.2}
      - {duration: 0.9, accel: 0.9}
      - {duration: 0.4, accel: -1.5}
      - {duration: 0.9, accel: 1.2}
      - {duration: 1.0, accel: -1.2}
      - {duration: 1.2, accel: 0.8}
      - {duration: 0.8, accel: -1.1}
      - {duration: 0.6, accel: 1.3}
      - {duration: 0.5, accel: -1.5}
      - {duration: 1.1, accel: 0.7}
      - {duration: 0.7, accel: -0.9}
      - {duration: 0.4, accel: 1.7}
      - {duration: 0.7, accel: -0.7}
      - {duration: 0.9, accel: 0.8}
      - {duration: 1.1, accel: -0.8}
      - {duration: 0.3, accel: 0.8}
      - {duration: 0.6, accel: -1.1}
      - {duration: 1.1, accel: 1.4}
      - {duration: 0.6, accel: -0.5}
      - {duration: 0.4, accel: 1.8}
      - {duration: 0.7, accel: -1.4}
      - {duration: 0.3, accel: 0.5}
      - {duration: 1.1, accel: -1.3}
      - {duration: 0.6, accel: 0.9}
      - {duration: 0.4, accel: -0.7}
      - {duration: 0.3, accel: 1.6}
      - {duration: 0.7, accel: -0.7}
      - {duration: 1.0, accel: 0.8}
      - {duration: 0.4, accel: -1.3}
      - {duration: 1.1, accel: 0.5}
      - {duration: 1.0, accel: -0.7}
      - {duration: 0.4, accel: 0.5}
      - {duration: 0.6, accel: -1.4}
      - {duration: 0.7, accel: 1.6}
      - {duration: 0.5, accel: -0.9}
      - {duration: 0.5, accel: 1.8}
      - {duration: 1.1, accel: -0.9}
      - {duration: 0.7, accel: 0.9}
      - {duration: 12.0, accel: 0.0}
followers:
  - {config: ../vehicle1.yaml, speed: 15.0, plant: {tau: 0.1, delay: 0.35}}
  - {config: ../vehicle2.yaml, speed: 15.0}
noise: {seed: 0, spacing: 0.0, speed: 0.0, accel: 0.0, v2v: 0.0}
driver:
  engage: 0.0
  brake: null
hil:
  noise: {accel: 0.03}   # m/s^2, the IMU's
  quantum: {accel: 0.01}
