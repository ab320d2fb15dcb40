# cut-in-close on the sedan profile: the same traffic, the car's own radar frame (RADAR_TRACK,
# its TRACK_ID) on the radar's channel.
base: ../sedan-road-base.yaml
name: fault-sedan-cut-in-close
road: [{kind: cut_in, vehicle: 1, start: 5.0, duration: 1.0, gap: 12.0, rel_speed: -5.0}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.1, min_spacing: 0.5,
         text: "SAFE_STOP (target too close): takeover request, braking at the limit"}
