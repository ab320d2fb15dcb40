# The radar stops reporting for 1 s. Own sensor lost: SAFE_STOP once the radar's 50 ms
# timeout has passed, seen at the next tick (bound: timeout + 2 ticks).
base: ../fault-base.yaml
name: fault-radar-dropout
faults: [{kind: drop, frame: RADAR_TARGET, start: 5.0, duration: 1.0}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.07, stopped: true,
         text: "SAFE_STOP (radar timeout), takeover request, jerk-limited stop"}
