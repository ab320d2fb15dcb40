# caccd receives SIGTERM in CACC: it sends a disengaged setpoint and exits, and the drive-by-
# wire hands the vehicle back to the driver at once.
base: ../fault-base.yaml
name: fault-daemon-sigterm
faults: [{kind: sigterm, start: 5.0}]
expect: {reaction: dbw, modes: [CACC, "OFF"], within: 0.03,
         text: "disengaged setpoint, control back to the driver, exit code 0"}
