# A car from the adjacent lane cuts into the follower's 30 m gap, 15 m ahead of it and
# 2 m/s slower, taking 2.5 s to change lanes: the radar's target changes (a new ID), CACC
# falls back to ACC, which opens the gap at ISO 15622's braking and follows the new car.
# The leader's V2V (2 m/s faster than the car now ahead) stays implausible against the
# radar, so the follower stays in ACC.
base: ../road-base.yaml
name: fault-cut-in
road: [{kind: cut_in, vehicle: 1, start: 5.0, duration: 2.5, gap: 15.0, rel_speed: -2.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK], within: 0.1, min_spacing: 5.0,
         iso_braking: true, text: "ACC_FALLBACK (target change: cut-in); ACC opens the gap, no takeover"}
