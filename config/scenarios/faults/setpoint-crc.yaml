# The setpoints reach the drive-by-wire with a corrupted CRC for 0.1 s: after three invalid
# ones in a row it falls back on its own (coast, then brake to a stop). The controller is
# not told: the bus contract has no actuator status frame.
base: ../fault-base.yaml
name: fault-setpoint-crc
faults: [{kind: corrupt_crc, frame: ACC_SETPOINT, start: 5.0, duration: 0.1}]
expect: {reaction: dbw, modes: [CACC], within: 0.04, stopped: true,
         text: "drive-by-wire fallback after 3 invalid setpoints: coast, then brake"}
