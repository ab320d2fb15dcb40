# v2v-spoofed while the leader brakes hard: a V2V speed 3 m/s too high (a spoofer hiding the
# braking) is implausible against the radar: ACC_FALLBACK, which brakes on the radar.
base: ../fault-base-braking.yaml
name: fault-braking-v2v-spoofed
faults: [{kind: offset, frame: V2V_IN, signal: speed, offset: 3.0, start: 5.0,
          duration: 1.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.03, stopped: true,
         text: "ACC_FALLBACK (V2V implausible) while the leader brakes, CACC again after 2 s"}
