# How often each shipped phase succeeds, with its interval, on the seeds tuning may use (0-99),
# calm and in light and moderate Dryden turbulence, with the sim's sensor noise on: 1200 flights
# of the full phase durations (the mission's 300 of 150 s take as long as the other 900). Seeds 100 and up are kept for checking (nothing is tuned on
# them): a checking campaign is this file with another seed range. Keys: docs/campaigns.md.
name: robustness
description: Take-off, cruise, landing and the full mission over seeds 0-99 in no, light and moderate turbulence, sensor noise on
phases: [takeoff, cruise, landing, mission]
seeds: {start: 0, count: 100}
turbulence: [none, light, moderate]
sensor_noise: [true]
perturbations:
  nominal: {}
variants:
  default: {}
