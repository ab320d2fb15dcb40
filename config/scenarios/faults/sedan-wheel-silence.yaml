# The sedan's ABS wheel-speed frame falls silent for 0.5 s (its DBC gives no cycle time: the
# profile's 50 ms timeout): the wheel-speed input times out and the controller stops safely.
base: ../sedan-fault-base.yaml
name: fault-sedan-wheel-silence
faults: [{kind: drop, frame: WHEEL_SPEEDS, start: 5.0, duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.07, stopped: true,
         text: "SAFE_STOP (wheel speed (WHEEL_SPEEDS) timeout)"}
