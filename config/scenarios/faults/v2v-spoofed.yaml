# The V2V speed claims 3 m/s more than the predecessor drives (a spoofed or wrong
# predecessor) for 1 s: the radar disagrees by more than 1.5 m/s at once.
base: ../fault-base.yaml
name: fault-v2v-spoofed
faults: [{kind: offset, frame: V2V_IN, signal: speed, offset: 3.0, start: 5.0,
          duration: 1.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.03,
         text: "ACC_FALLBACK (V2V implausible), CACC again after 2 s"}
