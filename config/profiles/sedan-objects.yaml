# The sedan (config/profiles/sedan.yaml) with an object radar of the Continental ARS408
# class on its radar channel instead of a single-target radar: each cycle the radar sends
# its object list (dbc/ars408/ars408_objects.dbc), and the daemon assembles the cycle and
# picks the vehicle in its lane (docs/traffic.md). The ESP's yaw rate bends the lane's
# window on a curve. The vehicle config binds the channels as for the sedan:
#   profile: sedan-objects
#   channels: {vehicle: {channel: can0}, radar: {channel: can1}, v2v: {channel: can2}}
name: sedan-objects
description: passenger car with an ARS408-class object radar, three channels
channels:
  vehicle:
    dbc: sedan/sedan_pt.dbc
    strict: false          # GATEWAY_INFO's reserved signal overlaps another (unused here)
  radar:
    dbc: ars408/ars408_objects.dbc
  v2v:
    dbc: cacc.dbc
messages:
  WHEEL_SPEEDS: {integrity: none, timeout: 0.05}     # the DBC gives no cycle time
  ESP_STATUS: {integrity: sedan-sum8}                # timeout: 5 cycles of 10 ms
  PEDALS: {integrity: none, timeout: 0.1}
  ACC_BUTTONS: {integrity: counter, timeout: 0.1}
  Obj_0_Status: {integrity: none, timeout: 0.15}     # 3 cycles of 50 ms
  Obj_1_General: {integrity: none, timeout: 0.15}
  ACC_REQUEST: {integrity: sedan-sum8}
inputs:
  radar:
    objects:
      count: Obj_0_Status.Obj_NofObjects
      cycle: Obj_0_Status.Obj_MeasCounter
      id: Obj_1_General.Obj_ID
      long_dist: Obj_1_General.Obj_DistLong
      lat_dist: Obj_1_General.Obj_DistLat
      rel_speed: Obj_1_General.Obj_VrelLong
      lat_speed: Obj_1_General.Obj_VrelLat
      motion:
        signal: Obj_1_General.Obj_DynProp
        moving: [moving, crossing_moving]
        stationary: [stationary, stationary_candidate, crossing_stationary]
        oncoming: [oncoming]
        stopped: [stopped]
    in_path:                 # cacc.target_select.InPath
      half_width: 1.75       # m, half a 3.5 m lane
      hysteresis: 0.5        # m the window widens for the current target
      confirm: 3             # cycles a nearer object waits before it takes over
      coast: 2               # cycles a target the radar missed is held
      stationary_above: 5.0  # m/s of own speed above which standing objects are ignored
      behind_bumper: 0.4     # m, the sensor behind the front bumper's face
      left_of_axis: 0.2      # m, the sensor left of the car's centre line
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
