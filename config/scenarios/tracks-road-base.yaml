# The road scenarios' platoon on the sedan-tracks profile (config/sedan/vehicle1-tracks.yaml):
# the same run as road-base, the follower's radar a 16-slot track radar whose slots the
# daemon reads every 50 ms, keeping their tracks and picking the in-path target itself.
base: road-base.yaml
name: tracks-road-base
description: Road base on the sedan-tracks profile - a track slot radar, the daemon's own selection
followers:
  - {config: ../sedan/vehicle1-tracks.yaml, speed: 20.0}
