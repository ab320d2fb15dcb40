# The fault catalogue's platoon (config/scenarios/faults/ extend it): vehicle 1 of Table 2
# follows the leader at 10 m/s on its desired spacing; the leader accelerates at 1 m/s^2
# from t = 4 s to 7 s (to 13 m/s), then cruises. Faults start at t = 5 s, mid-manoeuvre.
name: fault-base
description: Fault catalogue base - one follower, cruise, then the leader at +1 m/s^2 for 3 s
duration: 12.0
plant_step: 0.001
leader:
  tau: 0.067
  delay: 0.15
  speed: 10.0
  profile:
    kind: segments
    segments:
      - {duration: 4.0, accel: 0.0}
      - {duration: 3.0, accel: 1.0}
      - {duration: 5.0, accel: 0.0}
followers:
  - {config: ../vehicle1.yaml, speed: 10.0}
driver:
  engage: 0.0
  brake: null
