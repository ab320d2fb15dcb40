# cut-in on the sedan-objects profile: the same traffic, the radar's whole object list
# (ARS408 frames every 50 ms), the daemon choosing the in-path target itself.
# Its bound is the radar's: a nearer object takes over after 3 cycles in the lane
# (confirm), 150 ms, plus up to a cycle until the first of them.
base: ../objects-road-base.yaml
name: fault-objects-cut-in
road: [{kind: cut_in, vehicle: 1, start: 5.0, duration: 2.5, gap: 15.0, rel_speed: -2.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK], within: 0.25, min_spacing: 5.0,
         iso_braking: true, text: "ACC_FALLBACK (target change: cut-in); ACC opens the gap, no takeover"}
