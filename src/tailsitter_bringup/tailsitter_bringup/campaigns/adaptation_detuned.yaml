# Does the adaptation win back a detuned start? The shipped controller started with every
# channel's kp and ki x0.5 (gain_scale; the bounds as shipped, so each gain may still adapt up
# to its tuned value and beyond), adapting and frozen, against the tuned gains frozen, on the
# nominal vehicle. summary.md's "Recovery from detuned gains" table gives the share of the
# main tracking RMS gap (detuned frozen minus tuned frozen) the adaptation wins back, with a
# paired bootstrap interval over the seeds. Results and their reading: docs/control.md
# (Adaptation: measured).
#   python -m tailsitter_bringup.campaign adaptation_detuned
# Units: gain_scale dimensionless.
name: adaptation_detuned
phases: [takeoff, cruise, landing]
seeds: {start: 0, count: 100}     # tuning seeds only (0-99)
turbulence: [light]
sensor_noise: [true]
perturbations:
  nominal: {}
variants:                                  # the first is the reference of summary.md's paired tables
  frozen: {freeze_adaptation: true}        # the tuned (shipped) gains, law `none` on every channel
  detuned_frozen: {gain_scale: {kp: 0.5, ki: 0.5}, freeze_adaptation: true}
  detuned_adaptive: {gain_scale: {kp: 0.5, ki: 0.5}}   # the phase files' adaptation from the detuned start
recovery: {tuned: frozen, detuned: detuned_frozen, adapted: detuned_adaptive}
