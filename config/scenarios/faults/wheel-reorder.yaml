# Wheel-speed frames arrive swapped in pairs for 3 s: a counter behind the newest is an old
# frame, not new data.
base: ../fault-base.yaml
name: fault-wheel-reorder
faults: [{kind: reorder, frame: WHEEL_SPEED, start: 5.0, duration: 3.0}]
expect: {reaction: none, modes: [CACC], text: "CACC held; late frames counted as reordered"}
