# The fault catalogue's platoon on the sedan profile (config/sedan/vehicle1.yaml): the same
# run as fault-base, the follower on its car's own frames over three channels, so that the
# bus faults act on the car's messages (their checksums, counters and silence).
base: fault-base.yaml
name: sedan-fault-base
description: Fault catalogue base on the sedan profile - the car's own frames, three channels
followers:
  - {config: ../sedan/vehicle1.yaml, speed: 10.0}
