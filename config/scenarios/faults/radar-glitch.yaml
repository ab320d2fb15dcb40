# Two radar frames report the target 8 m further away: a spacing jump the relative speed
# cannot explain. Both are rejected as implausible; the controller does not lurch.
base: ../fault-base.yaml
name: fault-radar-glitch
faults: [{kind: offset, frame: RADAR_TARGET, signal: spacing, offset: 8.0, start: 5.0,
          duration: 0.02}]
expect: {reaction: none, modes: [CACC], text: "CACC held; the jumps rejected as implausible"}
