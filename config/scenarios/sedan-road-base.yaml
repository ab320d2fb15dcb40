# The road scenarios' platoon on the sedan profile (config/sedan/vehicle1.yaml): the same
# run as road-base, the follower on its car's own frames, its radar's target ID the
# RADAR_TRACK frame's TRACK_ID on the radar's own channel.
base: road-base.yaml
name: sedan-road-base
description: Road base on the sedan profile - the car's own frames, three channels
followers:
  - {config: ../sedan/vehicle1.yaml, speed: 20.0}
