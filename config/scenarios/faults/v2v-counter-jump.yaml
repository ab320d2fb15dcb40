# The V2V frames' alive counter jumps by 3 for 3 s: the frames are good, the ones the jumps
# skip are counted lost.
base: ../fault-base.yaml
name: fault-v2v-counter-jump
faults: [{kind: counter_jump, frame: V2V_IN, start: 5.0, duration: 3.0, step: 3}]
expect: {reaction: none, modes: [CACC], text: "CACC held; skipped counters counted lost"}
