# The leader leaves the lane over 3 s; a car 25 m ahead of it at the same speed, hidden
# behind it until then, becomes the follower's target (a new ID, farther). CACC falls back
# to ACC, and returns once the V2V it still receives agrees with the radar for 2 s.
base: ../road-base.yaml
name: fault-cut-out
road: [{kind: cut_out, vehicle: 1, start: 5.0, duration: 3.0, gap: 25.0, rel_speed: 0.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.4, min_spacing: 20.0,
         text: "ACC_FALLBACK (target change: cut-out), CACC again 2 s after V2V agrees"}
