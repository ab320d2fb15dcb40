# The road scenarios' platoon (config/scenarios/faults/cut-*.yaml extend it): vehicle 1 of
# Table 2 follows the leader at 20 m/s (72 km/h) on its desired spacing (30 m, a 1 s gap
# plus 10 m), the leader cruising throughout; from t = 5 s other traffic changes lanes
# around them (road:).
base: fault-base.yaml
name: road-base
description: Road base - one follower at 20 m/s behind a cruising leader, for cut-ins and cut-outs
duration: 16.0
leader:
  speed: 20.0
  profile:
    kind: segments
    segments:
      - {duration: 16.0, accel: 0.0}
followers:
  - {config: ../vehicle1.yaml, speed: 20.0}
