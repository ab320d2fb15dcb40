# The sedan's radar repeats its alive counter for 0.5 s: no new data, so the radar input
# ages past its timeout (5 cycles of 10 ms) and the controller stops safely.
base: ../sedan-fault-base.yaml
name: fault-sedan-radar-counter-repeat
faults: [{kind: counter_repeat, frame: RADAR_TRACK, start: 5.0, duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.07, stopped: true,
         text: "SAFE_STOP (radar (RADAR_TRACK) timeout)"}
