# Radar frames arrive 200 ms late for 1 s: the newest is older than the 50 ms timeout.
base: ../fault-base.yaml
name: fault-radar-delay
faults: [{kind: delay, frame: RADAR_TARGET, start: 5.0, duration: 1.0, delay: 0.2}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.07, stopped: true,
         text: "SAFE_STOP (radar timeout)"}
