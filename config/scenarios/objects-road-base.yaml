# The road scenarios' platoon on the sedan-objects profile (config/sedan/vehicle1-objects.yaml):
# the same run as road-base, the follower's radar an ARS408-class object radar whose whole
# list the daemon reads every 50 ms, picking the in-path target itself.
base: road-base.yaml
name: objects-road-base
description: Road base on the sedan-objects profile - an object radar, the daemon's own selection
followers:
  - {config: ../sedan/vehicle1-objects.yaml, speed: 20.0}
