# Does the gain adaptation earn its keep? The shipped controller against the same controller
# with its gains frozen (every channel's adaptation law `none`), and the paper's scheme, on the
# nominal vehicle, on vehicles that differ from the one the gains were tuned on, and on
# vehicles that change in flight. Paired by seed: the same seed flies the same gusts and noise
# in every variant; summary.md compares each variant with `frozen` (success difference and the
# phase's main tracking RMS, summary.MAIN_TRACKING). Results and their reading: docs/control.md
# (Adaptation: measured).
#   python -m tailsitter_bringup.campaign src/tailsitter_bringup/tailsitter_bringup/campaigns/adaptation.yaml
# Units: scales dimensionless, cm0_offset dimensionless (added to C_m0), times s.
name: adaptation
phases: [takeoff, cruise, landing, mission]
seeds: {start: 0, count: 100}     # tuning seeds only (0-99)
turbulence: [light]
sensor_noise: [true]
perturbations:                    # sim.perturbation keys, plus sim.faults under `faults`
  nominal: {}
  mass_x1.25: {mass_scale: 1.25}
  thrust_x0.8: {thrust_scale: 0.8}
  elevator_x0.5: {surface_effectiveness: {delta_e: 0.5}}
  aileron_rudder_x0.5: {surface_effectiveness: {delta_a: 0.5, delta_r: 0.5}}
  cm0_offset: {cm0_offset: 0.05}  # a CG shift: as much pitching moment as 0.1 rad of elevator
  actuator_lag_50ms: {actuator_lag: {delta_a: 0.05, delta_e: 0.05, delta_t: 0.05, delta_r: 0.05}}
  # faults at t = 10 s: mid take-off, a third into the cruise, an eighth into the landing, in the mission's climb
  thrust_fault_x0.7: {faults: [{t: 10.0, kind: thrust_scale, value: 0.7}]}
  elevator_fault_x0.5: {faults: [{t: 10.0, kind: surface_effectiveness, channel: delta_e, value: 0.5}]}
variants:                              # the first is the reference of summary.md's paired tables
  frozen: {freeze_adaptation: true}    # the shipped gains, law `none` on every channel (config.frozen_adaptation)
  adaptive: {}                         # the phase files as shipped (docs/control.md, adaptation per channel)
  certainty_equivalence: {preset: certainty_equivalence}  # gains scaled by b_0 / b_hat from the rls on the surfaces
  paper_scheme: {preset: paper_scheme} # the same gains adapted by eqs 33-35 from the wnn, as the paper prints it
                                       # (the mission: every channel set, phases/mission.yaml)
