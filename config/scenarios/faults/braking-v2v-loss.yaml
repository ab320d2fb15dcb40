# v2v-loss while the leader brakes hard: ACC on the radar alone follows the braking leader
# without its feed-forward, then CACC again 2 s after V2V is back.
base: ../fault-base-braking.yaml
name: fault-braking-v2v-loss
faults: [{kind: v2v_loss, start: 5.0, duration: 1.0}]
expect: {reaction: mode, modes: [CACC, ACC_FALLBACK, CACC], within: 0.15, stopped: true,
         text: "ACC_FALLBACK (V2V stale) while the leader brakes, CACC again after 2 s"}
