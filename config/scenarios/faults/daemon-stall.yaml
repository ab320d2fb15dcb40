# caccd is stopped (SIGSTOP) for 0.2 s. The drive-by-wire sees stale setpoints after 50 ms
# and falls back; the daemon, resumed, finds it missed 20 ticks and goes to SAFE_STOP.
base: ../fault-base.yaml
name: fault-daemon-stall
faults: [{kind: sigstop, start: 5.0, duration: 0.2}]
expect: {reaction: dbw, modes: [CACC, SAFE_STOP], within: 0.06, stopped: true,
         text: "drive-by-wire fallback (stale setpoints); caccd SAFE_STOP on resume"}
