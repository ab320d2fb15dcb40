# The HMI repeats its alive counter for 1 s: no new data, so the HMI times out after 100 ms
# (bound: timeout + one 20 ms HMI period + a tick).
base: ../fault-base.yaml
name: fault-hmi-counter-repeat
faults: [{kind: counter_repeat, frame: DRIVER_HMI, start: 5.0, duration: 1.0}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.13, stopped: true,
         text: "SAFE_STOP (HMI lost)"}
