# The predecessor's V2V speed freezes at t = 5 s (11 m/s) while it accelerates at 1 m/s^2:
# the radar's view departs from it by the 1.5 m/s tolerance 1.5 s later (bound: 1.5 s +
# V2V latency + 2 ticks). CACC returns 2 s after the fault ends.
base: ../fault-base.yaml
name: fault-v2v-stuck
faults: [{kind: stuck, frame: V2V_IN, signal: speed, start: 5.0, duration: 2.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 1.55,
         text: "ACC_FALLBACK (V2V implausible against the radar), CACC again after 2 s"}
