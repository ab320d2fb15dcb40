# The track slot radar's slot 3 (a clutter object: the guard rail's posts fill the slots
# after the predecessor's) with a spoiled checksum for 2 s: each of its frames is refused
# and counted as a checksum failure, the slot's track expires, and the target, in slot 0,
# is untouched. The radar's other slots go on, so CACC holds.
base: ../tracks-road-base.yaml
name: fault-tracks-slot-checksum
road: [{kind: roadside, vehicle: 1, start: 1.0, gap: 20.0, lateral: -2.6}]
faults: [{kind: corrupt_crc, frame: RADAR_TRACK_03, start: 5.0, duration: 2.0}]
expect: {reaction: none, modes: [CACC], min_spacing: 20.0,
         text: "CACC held; the slot's frames counted as checksum failures"}
