# The sedan (config/profiles/sedan.yaml) with a radar in the fixed track slot layout (the
# Delphi ESR class, as many car makers' radars) on its radar channel: 16 slot messages
# (dbc/sedan/sedan_radar_tracks.dbc), each with its own alive counter and the car maker's
# byte-sum checksum, all sent every 50 ms. The daemon keeps the slots' tracks and picks the
# vehicle in its lane (docs/traffic.md). The vehicle config binds the channels as for the
# sedan:
#   profile: sedan-tracks
#   channels: {vehicle: {channel: can0}, radar: {channel: can1}, v2v: {channel: can2}}
name: sedan-tracks
description: passenger car with a 16-slot track radar, three channels
channels:
  vehicle:
    dbc: sedan/sedan_pt.dbc
    strict: false          # GATEWAY_INFO's reserved signal overlaps another (unused here)
  radar:
    dbc: sedan/sedan_radar_tracks.dbc
  v2v:
    dbc: cacc.dbc
messages:
  WHEEL_SPEEDS: {integrity: none, timeout: 0.05}     # the DBC gives no cycle time
  ESP_STATUS: {integrity: sedan-sum8}                # timeout: 5 cycles of 10 ms
  PEDALS: {integrity: none, timeout: 0.1}
  ACC_BUTTONS: {integrity: counter, timeout: 0.1}
  RADAR_TRACK_*: {integrity: sedan-sum8, timeout: 0.15}   # each slot: 3 cycles of 50 ms
  ACC_REQUEST: {integrity: sedan-sum8}
inputs:
  radar:
    slots:
      messages: [RADAR_TRACK_00, RADAR_TRACK_01, RADAR_TRACK_02, RADAR_TRACK_03,
                 RADAR_TRACK_04, RADAR_TRACK_05, RADAR_TRACK_06, RADAR_TRACK_07,
                 RADAR_TRACK_08, RADAR_TRACK_09, RADAR_TRACK_10, RADAR_TRACK_11,
                 RADAR_TRACK_12, RADAR_TRACK_13, RADAR_TRACK_14, RADAR_TRACK_15]
      valid: TRACK_VALID              # each slot message's own signals
      new_track: TRACK_NEW
      long_dist: TRACK_LONG_DIST
      lat_dist: TRACK_LAT_DIST
      rel_speed: TRACK_REL_SPEED
      lat_speed: TRACK_LAT_SPEED
      motion: {signal: TRACK_MOTION, moving: [moving], stationary: [stationary],
               oncoming: [oncoming]}
    in_path:                 # cacc.target_select.InPath
      half_width: 1.75       # m, half a 3.5 m lane
      hysteresis: 0.5        # m the window widens for the current target
      confirm: 3             # cycles a nearer object waits before it takes over
      coast: 2               # cycles a target the radar missed is held
      stationary_above: 5.0  # m/s of own speed above which standing objects are ignored
      behind_bumper: 0.6     # m, the sensor behind the front bumper's face
      left_of_axis: 0.0      # m, the sensor on the car's centre line
  speed:
    mean_of: [WHEEL_SPEEDS.WHEEL_SPEED_FL, WHEEL_SPEEDS.WHEEL_SPEED_FR,
              WHEEL_SPEEDS.WHEEL_SPEED_RL, WHEEL_SPEEDS.WHEEL_SPEED_RR]
    unit: km/h
  accel:
    signal: ESP_STATUS.LONG_ACCEL
    positive: forward
    yaw_rate: ESP_STATUS.YAW_RATE
  driver:
    engage: {signal: ACC_BUTTONS.CRUISE_BUTTONS, equals: [DECEL_SET, RES_ACCEL]}
    cancel: {signal: ACC_BUTTONS.CRUISE_BUTTONS, equals: CANCEL}
    brake: ESP_STATUS.BRAKE_PRESSED
    gas: PEDALS.GAS_PEDAL
  v2v: {contract: V2V_IN, channel: v2v}
outputs:
  setpoint:
    accel: ACC_REQUEST.ACCEL_CMD
    set:
      ACC_ENABLED: engaged
      PERMIT_BRAKING: engaged
      CANCEL_REQ: takeover
  status: {channel: v2v}
  v2v: {contract: V2V_OUT, channel: v2v}
