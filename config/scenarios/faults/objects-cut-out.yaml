# cut-out on the sedan-objects profile: the same traffic, the radar's whole object list
# (ARS408 frames every 50 ms), the daemon choosing the in-path target itself.
base: ../objects-road-base.yaml
name: fault-objects-cut-out
road: [{kind: cut_out, vehicle: 1, start: 5.0, duration: 3.0, gap: 25.0, rel_speed: 0.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.4, min_spacing: 20.0,
         text: "ACC_FALLBACK (target change: cut-out), CACC again 2 s after V2V agrees"}
