# The radar's spacing jumps 8 m for 0.5 s (a target switch): three implausible frames in a
# row invalidate the radar.
base: ../fault-base.yaml
name: fault-radar-jump
faults: [{kind: offset, frame: RADAR_TARGET, signal: spacing, offset: 8.0, start: 5.0,
          duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.05, stopped: true,
         text: "SAFE_STOP (radar invalid: spacing jumps)"}
