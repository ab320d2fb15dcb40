# daemon-stall while the leader brakes hard: caccd stopped for 0.2 s; the drive-by-wire
# coasts on stale setpoints, then caccd resumes into SAFE_STOP.
base: ../fault-base-braking.yaml
name: fault-braking-daemon-stall
faults: [{kind: sigstop, start: 5.0, duration: 0.2}]
expect: {reaction: dbw, modes: [CACC, SAFE_STOP], within: 0.06, stopped: true,
         text: "drive-by-wire fallback (stale setpoints) while the leader brakes; caccd SAFE_STOP on resume"}
