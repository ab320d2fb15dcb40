# Radar frames with a corrupted E2E CRC for 0.5 s: three in a row make the radar invalid
# (bound: 3 frames + 2 ticks).
base: ../fault-base.yaml
name: fault-radar-crc
faults: [{kind: corrupt_crc, frame: RADAR_TARGET, start: 5.0, duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.05, stopped: true,
         text: "SAFE_STOP (radar invalid: 3 bad frames)"}
