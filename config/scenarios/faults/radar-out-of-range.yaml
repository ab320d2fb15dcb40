# Radar frames with a good CRC whose spacing is the raw maximum (327.675 m, outside the DBC
# range) for 0.5 s: rejected as out of range, three in a row invalidate the radar.
base: ../fault-base.yaml
name: fault-radar-out-of-range
faults: [{kind: out_of_range, frame: RADAR_TARGET, signal: spacing, start: 5.0,
          duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.05, stopped: true,
         text: "SAFE_STOP (radar invalid: out-of-range values)"}
