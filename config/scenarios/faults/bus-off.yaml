# Bus-off needs a CAN controller with error counters; neither vcan nor python-can's virtual
# bus has one. On can0, can-up@.service's restart-ms recovers from it.
base: ../fault-base.yaml
name: fault-bus-off
faults: [{kind: bus_off, start: 5.0, reason: "vcan and the virtual bus have no CAN controller or error counters"}]
expect: {reaction: none, modes: [CACC], text: "not emulable on this bus"}
