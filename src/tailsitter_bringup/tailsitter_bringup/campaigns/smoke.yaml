# A small campaign the tests fly: 2-second flights, two seeds, a variant and a perturbation
# axis, so that every part of the runner (resolution, engine, table, summary, paired
# comparisons) is exercised in a few seconds. Keys: docs/campaigns.md.
name: smoke
description: Two-second take-off and cruise flights, nominal and with a slow elevator, adaptive and frozen
phases: [takeoff, cruise]
seeds: {start: 0, count: 2}
turbulence: [none, light]
sensor_noise: [true]
overrides:
  duration_s: 2.0              # s: short flights (the criteria are judged on these 2 s)
perturbations:
  nominal: {}
  slow_elevator:
    actuator_lag: {delta_e: 0.05}   # s, first-order lag of the elevator servo
variants:
  adaptive: {}
  frozen: {freeze_adaptation: true}
