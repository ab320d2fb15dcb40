# clutter on the sedan-tracks profile: the radar reports the objects it sees in its 16 track
# slots, and the daemon picks the in-path target itself, holding a target it missed.
base: ../tracks-road-base.yaml
name: fault-tracks-clutter
road:
  - {kind: adjacent, vehicle: 1, start: 5.0, gap: 2.0, rel_speed: 0.3}
  - {kind: adjacent, vehicle: 1, start: 5.0, gap: 12.0, rel_speed: -0.2, lateral: 3.1}
  - {kind: roadside, vehicle: 1, start: 5.0, gap: 20.0, lateral: -2.6}
  - {kind: roadside, vehicle: 1, start: 5.0, gap: 150.0, lateral: 0.0}
  - {kind: drop, vehicle: 1, start: 5.0, every: 10}
expect: {reaction: none, modes: [CACC], min_spacing: 20.0,
         text: "CACC held; no clutter object becomes the target, a missed cycle is held"}
