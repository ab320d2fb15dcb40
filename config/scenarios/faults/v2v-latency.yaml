# A V2V latency spike: 200 ms extra for 0.5 s, past the 100 ms timeout. The last frame on
# time arrives D_c = 20 ms after the start (bound: D_c + timeout + 3 ticks for sampling,
# the status frame and scheduling).
base: ../fault-base.yaml
name: fault-v2v-latency
faults: [{kind: v2v_latency, start: 5.0, duration: 0.5, delay: 0.2}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.15,
         text: "ACC_FALLBACK (V2V stale), CACC again after 2 s"}
