# setpoint-crc while the leader brakes hard: three corrupted setpoints in a row make the
# drive-by-wire fall back (coast, then brake) until caccd acknowledges with a disengaged one.
base: ../fault-base-braking.yaml
name: fault-braking-setpoint-crc
faults: [{kind: corrupt_crc, frame: ACC_SETPOINT, start: 5.0, duration: 0.1}]
expect: {reaction: dbw, modes: [CACC], within: 0.04, stopped: true,
         text: "drive-by-wire fallback after 3 invalid setpoints while the leader brakes"}
