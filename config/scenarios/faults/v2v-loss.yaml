# The V2V link loses every frame sent for 1 s: the frames already in flight (D_c = 20 ms)
# still arrive, then V2V is stale after its 100 ms timeout (bound: D_c + timeout + 3 ticks
# for sampling, the status frame and scheduling); CACC again after 2 s of good V2V.
base: ../fault-base.yaml
name: fault-v2v-loss
faults: [{kind: v2v_loss, start: 5.0, duration: 1.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.15,
         text: "ACC_FALLBACK (V2V stale), jerk-limited, CACC again after 2 s"}
