# What a radar sees beside the platoon and must never take for the target: from t = 5 s a
# car in the next lane, 2 m ahead of the follower and slowly pulling past it, another at
# the far side of its lane, a guard rail's posts every 20 m on the right shoulder, a
# gantry over the lane every 150 m; the radar misses each object one cycle in 10. The
# follower's lane keeps its predecessor, and CACC holds.
base: ../road-base.yaml
name: fault-clutter
road:
  - {kind: adjacent, vehicle: 1, start: 5.0, gap: 2.0, rel_speed: 0.3}
  - {kind: adjacent, vehicle: 1, start: 5.0, gap: 12.0, rel_speed: -0.2, lateral: 3.1}
  - {kind: roadside, vehicle: 1, start: 5.0, gap: 20.0, lateral: -2.6}
  - {kind: roadside, vehicle: 1, start: 5.0, gap: 150.0, lateral: 0.0}
  - {kind: drop, vehicle: 1, start: 5.0, every: 10}
expect: {reaction: none, modes: [CACC], min_spacing: 20.0,
         text: "CACC held; no clutter object becomes the target, a missed cycle is held"}
