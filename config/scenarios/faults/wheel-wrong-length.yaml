# Wheel-speed frames one byte short for 0.5 s: rejected by length, three in a row
# invalidate the input.
base: ../fault-base.yaml
name: fault-wheel-wrong-length
faults: [{kind: wrong_length, frame: WHEEL_SPEED, start: 5.0, duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.05, stopped: true,
         text: "SAFE_STOP (wheel speed invalid: wrong length)"}
