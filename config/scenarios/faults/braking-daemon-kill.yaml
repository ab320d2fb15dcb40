# daemon-kill while the leader brakes hard: no controller at all; the drive-by-wire coasts
# for 0.5 s, then brakes to a stop on its own.
base: ../fault-base-braking.yaml
name: fault-braking-daemon-kill
faults: [{kind: sigkill, start: 5.0}]
expect: {reaction: dbw, modes: [CACC], within: 0.06, stopped: true,
         text: "drive-by-wire fallback while the leader brakes: coast, then brake to a stop"}
