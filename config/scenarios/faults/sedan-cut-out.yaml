# cut-out on the sedan profile: the same traffic, the car's own radar frame (RADAR_TRACK,
# its TRACK_ID) on the radar's channel.
base: ../sedan-road-base.yaml
name: fault-sedan-cut-out
road: [{kind: cut_out, vehicle: 1, start: 5.0, duration: 3.0, gap: 25.0, rel_speed: 0.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.4, min_spacing: 20.0,
         text: "ACC_FALLBACK (target change: cut-out), CACC again 2 s after V2V agrees"}
