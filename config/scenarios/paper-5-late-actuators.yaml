# paper-5 with every follower's actuator 50 ms slower than its config believes: the predictor
# compensates D_i, the vehicle delays by D_i + 0.05 s. What an underestimated delay does to
# the platoon, beside paper-5 itself (docs/debugging.md, its table of both).
base: paper-5
name: paper-5-late-actuators
description: paper-5 with each follower's input delay 50 ms longer than its config says
followers:
  - {config: ../vehicle1.yaml, speed: 10.0, spacing: 19.5, plant: {delay: 0.35}}
  - {config: ../vehicle2.yaml, speed: 10.0, plant: {delay: 0.65}}
  - {config: ../vehicle3.yaml, speed: 10.0, plant: {delay: 0.45}}
  - {config: ../vehicle4.yaml, speed: 10.0, plant: {delay: 0.35}}
