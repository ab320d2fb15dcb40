# cut-in-close on the sedan-objects profile: the same traffic, the radar's whole object list
# (ARS408 frames every 50 ms), the daemon choosing the in-path target itself.
# Its bound is the radar's: a nearer object takes over after 3 cycles in the lane
# (confirm), 150 ms, plus up to a cycle until the first of them.
base: ../objects-road-base.yaml
name: fault-objects-cut-in-close
road: [{kind: cut_in, vehicle: 1, start: 5.0, duration: 1.0, gap: 12.0, rel_speed: -5.0}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.25, min_spacing: 0.5,
         text: "SAFE_STOP (target too close): takeover request, braking at the limit"}
