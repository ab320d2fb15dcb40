# 15 % of the radar frames are lost for 3 s (seeded: at most 2 in a row here, 30 ms, well
# inside the 50 ms timeout). The controller rides it out.
base: ../fault-base.yaml
name: fault-radar-loss-15
faults: [{kind: drop, frame: RADAR_TARGET, start: 5.0, duration: 3.0, rate: 0.15}]
expect: {reaction: none, modes: [CACC], text: "CACC held; lost frames counted"}
