# A car cuts in 12 m ahead of the follower, 5 m/s slower, in 1 s: when the radar takes it
# (halfway across) the gap is 9.5 m, closing at 5 m/s, and even ACC's ISO 15622 braking
# could not keep 2 m of it after the actuator's 0.37 s. The daemon requests a takeover and
# brakes at its limit; the spacing stays positive.
base: ../road-base.yaml
name: fault-cut-in-close
road: [{kind: cut_in, vehicle: 1, start: 5.0, duration: 1.0, gap: 12.0, rel_speed: -5.0}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.1, min_spacing: 0.5,
         text: "SAFE_STOP (target too close): takeover request, braking at the limit"}
