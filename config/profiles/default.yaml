# The default vehicle profile: our own bus contract, dbc/cacc.dbc, on one channel. Every
# frame carries the contract's AUTOSAR E2E profile 1 header; the timeouts are the vehicle
# config's (timeouts:). A vehicle config without a profile: line uses this one, its bus:
# section binding the channel.
name: default
description: the cacc bus contract (dbc/cacc.dbc) on one channel
channels:
  vehicle: {}
inputs:
  radar: {contract: RADAR_TARGET, channel: vehicle}
  speed: {contract: WHEEL_SPEED, channel: vehicle}
  accel: {contract: IMU_ACCEL, channel: vehicle}
  driver: {contract: DRIVER_HMI, channel: vehicle}
  v2v: {contract: V2V_IN, channel: vehicle}
outputs:
  setpoint: {contract: ACC_SETPOINT, channel: vehicle}
  status: {channel: vehicle}
  v2v: {contract: V2V_OUT, channel: vehicle}
