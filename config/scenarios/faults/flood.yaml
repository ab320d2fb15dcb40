# A babbling node sends an unknown ID every millisecond for 3 s. The daemon's receive
# filters drop it; the tick keeps its rate.
base: ../fault-base.yaml
name: fault-flood
faults: [{kind: flood, start: 5.0, duration: 3.0, period: 0.001}]
expect: {reaction: none, modes: [CACC], text: "CACC held; unknown IDs filtered"}
