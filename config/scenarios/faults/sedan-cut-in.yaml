# cut-in on the sedan profile: the same traffic, the car's own radar frame (RADAR_TRACK,
# its TRACK_ID) on the radar's channel.
base: ../sedan-road-base.yaml
name: fault-sedan-cut-in
road: [{kind: cut_in, vehicle: 1, start: 5.0, duration: 2.5, gap: 15.0, rel_speed: -2.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK], within: 0.1, min_spacing: 5.0,
         iso_braking: true, text: "ACC_FALLBACK (target change: cut-in); ACC opens the gap, no takeover"}
