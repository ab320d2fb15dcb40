# The fault catalogue's platoon when a fault meets a closing gap (config/scenarios/faults/
# braking-*.yaml extend it): vehicle 1 of Table 2 follows the leader at 20 m/s (72 km/h) on
# its desired spacing (30 m, a 1 s gap plus 10 m); from t = 5 s, when the faults start, the
# leader brakes at -3.5 m/s^2 (ISO 15622's average limit for ACC, here for the car ahead)
# to a standstill (5.7 s) and stays there.
base: fault-base.yaml
name: fault-base-braking
description: Fault catalogue base - one follower at 20 m/s, the leader braking at -3.5 m/s^2 to a stop from the fault's start
duration: 16.0
leader:
  speed: 20.0
  profile:
    kind: segments
    segments:
      - {duration: 5.0, accel: 0.0}
      - {duration: 6.0, accel: -3.5}
      - {duration: 5.0, accel: 0.0}
followers:
  - {config: ../vehicle1.yaml, speed: 20.0}
