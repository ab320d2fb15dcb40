# Vehicle 1 of Table 2 on the sedan-tracks profile: the sedan with a track slot radar,
# its buses bound to can0..can2.
# Ts and r from Table 3.
vehicle:
  id: 1
  tau: 0.067            # s, actuator lag tau_1
  delay: 0.3            # s, input delay D_1 (multiple of ts)
  wheel_radius: 0.3     # m, dynamic rolling radius of the rear wheels
  length: 4.0           # m
preceding:              # vehicle 0
  tau: 0.067            # s, tau_0
  delay: 0.15           # s, D_0
  comm_delay: 0.02      # s, D_c,0: V2V latency
controller:
  ts: 0.01              # s, sampling period (Table 3)
  alpha: 7.5
  b: 12.5
  c: 0.0
  headway: 1.0          # s, h_1
  standstill: 10.0      # m, r_1 (Table 3)
fallback:               # ACC law when V2V is stale or implausible
  headway: 2.0          # s
  speed_tolerance: 1.5  # m/s, V2V speed vs radar-derived speed
  return_delay: 2.0     # s of good V2V before returning to CACC
limits:
  accel_min: -6.0       # m/s^2
  accel_max: 2.5        # m/s^2
  jerk_max: 50.0        # m/s^3
  safe_stop_decel: -3.0 # m/s^2
  safe_stop_jerk: 5.0   # m/s^3
  transition_jerk: 2.5  # m/s^3, CACC <-> ACC changes
timeouts:               # s
  radar: 0.05
  wheel_speed: 0.05
  imu: 0.05
  v2v: 0.1
  hmi: 0.1
  bad_frames: 3
profile: sedan-tracks  # config/profiles/sedan-tracks.yaml: the sedan with a 16-slot track radar
channels:               # each of the profile's logical channels on this PC
  vehicle: {channel: can0}   # powertrain CAN
  radar: {channel: can1}     # the forward radar's private CAN
  v2v: {channel: can2}       # the V2V gateway
bus:
  interface: socketcan   # every channel's interface unless it names its own
  channel: null         # the profile's channels are bound above
realtime:
  sched_fifo_priority: null   # e.g. 50; needs CAP_SYS_NICE
  cpu_affinity: null          # e.g. [1]
  gc_freeze: true
  cpu_dma_latency: null       # e.g. 0: keep idle CPUs out of deep sleep (root or udev rule)
  lock_memory: true           # mlockall: no page read back from disk mid-tick (CAP_IPC_LOCK)
logging:
  level: INFO
  summary_period: 10.0  # s
