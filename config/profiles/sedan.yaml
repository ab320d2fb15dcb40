# A mid-size passenger car on its own DBCs (dbc/sedan/): the powertrain bus, the forward
# radar's private CAN and the V2V gateway, three channels. The vehicle config binds them:
#   profile: sedan
#   channels: {vehicle: {channel: can0}, radar: {channel: can1}, v2v: {channel: can2}}
# The acceleration request and the ESP frame carry the car maker's byte-sum checksum, the
# cacc.checksums plug-in sedan-sum8 (plugins/cacc-checksum-sedan).
name: sedan
description: passenger car, powertrain + radar + V2V gateway on three channels
channels:
  vehicle:
    dbc: sedan/sedan_pt.dbc
    strict: false          # GATEWAY_INFO's reserved signal overlaps another (unused here)
  radar:
    dbc: sedan/sedan_radar.dbc
  v2v:
    dbc: cacc.dbc
messages:
  WHEEL_SPEEDS: {integrity: none, timeout: 0.05}     # the DBC gives no cycle time
  ESP_STATUS: {integrity: sedan-sum8}                # timeout: 5 cycles of 10 ms
  PEDALS: {integrity: none, timeout: 0.1}
  ACC_BUTTONS: {integrity: counter, timeout: 0.1}
  RADAR_TRACK: {integrity: counter}
  ACC_REQUEST: {integrity: sedan-sum8}
inputs:
  radar:
    spacing: RADAR_TRACK.LONG_DIST
    rel_speed: RADAR_TRACK.REL_SPEED
    valid: RADAR_TRACK.TRACK_VALID
    target_id: RADAR_TRACK.TRACK_ID
  speed:
    mean_of: [WHEEL_SPEEDS.WHEEL_SPEED_FL, WHEEL_SPEEDS.WHEEL_SPEED_FR,
              WHEEL_SPEEDS.WHEEL_SPEED_RL, WHEEL_SPEEDS.WHEEL_SPEED_RR]
    unit: km/h
  accel:
    signal: ESP_STATUS.LONG_ACCEL
    positive: forward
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
