# Every IMU frame arrives twice for 3 s: the copy repeats the alive counter, so it is no new
# data, and is counted.
base: ../fault-base.yaml
name: fault-imu-duplicate
faults: [{kind: duplicate, frame: IMU_ACCEL, start: 5.0, duration: 3.0}]
expect: {reaction: none, modes: [CACC], text: "CACC held; copies counted as repeated"}
