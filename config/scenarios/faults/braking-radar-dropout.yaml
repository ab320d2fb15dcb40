# radar-dropout while the leader brakes hard (fault-base-braking): the radar stops reporting
# for 1 s as the car ahead brakes at -3.5 m/s^2. SAFE_STOP brakes blind at its own -3 m/s^2,
# less than the leader's: the 30 m gap must absorb the difference.
base: ../fault-base-braking.yaml
name: fault-braking-radar-dropout
faults: [{kind: drop, frame: RADAR_TARGET, start: 5.0, duration: 1.0}]
expect: {reaction: mode, modes: [CACC, SAFE_STOP], within: 0.07, stopped: true,
         text: "SAFE_STOP (radar timeout) while the leader brakes; stops short of it"}
