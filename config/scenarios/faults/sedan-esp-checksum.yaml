# The sedan's ESP frame (its acceleration and brake pedal) with a spoiled car-maker checksum
# for 0.5 s: three in a row make the IMU input invalid (bound: 3 frames + 2 ticks).
base: ../sedan-fault-base.yaml
name: fault-sedan-esp-checksum
faults: [{kind: corrupt_crc, frame: ESP_STATUS, start: 5.0, duration: 0.5}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.05, stopped: true,
         text: "SAFE_STOP (IMU (ESP_STATUS) invalid: 3 bad frames)"}
