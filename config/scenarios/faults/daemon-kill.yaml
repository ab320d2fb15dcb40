# caccd is killed (SIGKILL): no last word. The drive-by-wire sees stale setpoints after
# 50 ms, coasts for 0.5 s, then brakes to a stop.
base: ../fault-base.yaml
name: fault-daemon-kill
faults: [{kind: sigkill, start: 5.0}]
expect: {reaction: dbw, modes: [CACC], within: 0.06, stopped: true,
         text: "drive-by-wire fallback: coast, then brake to a stop"}
