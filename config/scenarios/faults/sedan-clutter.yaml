# clutter on the sedan profile: the same road, the car's own radar frame (RADAR_TRACK) from
# a radar that selects its target itself, as the default profile's does.
base: ../sedan-road-base.yaml
name: fault-sedan-clutter
road:
  - {kind: adjacent, vehicle: 1, start: 5.0, gap: 2.0, rel_speed: 0.3}
  - {kind: adjacent, vehicle: 1, start: 5.0, gap: 12.0, rel_speed: -0.2, lateral: 3.1}
  - {kind: roadside, vehicle: 1, start: 5.0, gap: 20.0, lateral: -2.6}
  - {kind: roadside, vehicle: 1, start: 5.0, gap: 150.0, lateral: 0.0}
  - {kind: drop, vehicle: 1, start: 5.0, every: 10}
expect: {reaction: none, modes: [CACC], min_spacing: 20.0,
         text: "CACC held; no clutter object becomes the target, a missed cycle is held"}
