# Error frames (protocol violation) every 5 ms for 3 s.
base: ../fault-base.yaml
name: fault-error-frames
faults: [{kind: error_frames, start: 5.0, duration: 3.0, period: 0.005}]
expect: {reaction: none, modes: [CACC], text: "CACC held; error frames ignored"}
