# Take-off (paper section 5.3): vertical climb from the ground to 10 m, then hover.
# Units: m, m/s, rad, rad/s, s; throttle 0..1. Gains are the per-sample gains of eq 32
# (ki = Ki * dt, kd = Kd / dt). Channel roles in hover: docs/control.md.
phase: takeoff
description: Climb vertically from the ground to 10 m on the tail and hover there
vehicle: vbat
sim:
  rate_hz: 100.0
initial_state:           # Table 1
  pn: 0.0
  pe: 0.0
  pd: 0.0
  u: 0.0
  v: 0.0
  w: 0.0
  p: 0.0
  q: 0.0
  r: 0.0
  phi: 0.0
  theta: 1.5707963267948966   # pi/2: standing on the tail, body x up
  psi: 0.0
  notes: Table 1 as printed; pd = 0 is the ground, where the vehicle stands at rest on its tail.
initial_command: trim_hover   # thrust = weight: the vehicle rests on the ground until the PIDs add thrust
identifiers:
  drive: rls               # its sensitivity has the plant's sign and magnitude in turbulence: the
  run:                     # certainty-equivalence channels scale by it (docs/control.md)
    wnn: {}
    rls: {}
controller:
  dt_s: 0.01
  airspeed_filter_s: 0.5    # s, wind-along-path low-pass of the airspeed (docs/control.md)
  sensitivity_clip: 10.0
  wind:                     # estimated from the lean it takes to hold position (tailsitter_awpid.wind, docs/control.md)
    source: hover_force
    filter_s: 0.17          # s, the observer's double pole: a gust's lean arrives sooner (0.3: seeds 10 and 97 drifted 1.38, 1.26 m; docs/control.md)
    hover_drag_per_mass_per_m: 0.3   # 1/m: 0.454 N/(m/s)^2 on the belly (Plant.forces_moments) / 1.5 kg
  guidance:
    kind: takeoff
    target_altitude_m: 10.0
    climb_rate_mps: 1.0
    climb_accel_mps2: 0.5
    outer:
      max_tilt_rad: 0.15   # rad: the lean limit in calm air (below 10 deg)
      heading_rad: 0.0     # belly faces north at the start, as in Table 1 (psi = 0); then the weathervane
      wind:
        lean_margin_rad: 0.1     # rad of feedback lean beyond the wind's lean
        drift_scale_m: 0.3       # m of drift weighing as much as that lean: kp_pos 3.27 /s^2, kd_pos 2.56 /s (LQR)
        max_lean_rad: 0.41       # 23.5 deg: with the elevator's wind trim the tilt exceeds the reference by 1.5 deg at most, the criterion caps at 25
        elevator_trim_rad_per_mps2: 0.043   # rad per m/s^2 of wind push on the belly: trim_hover_in_wind's elevator at 4 m/s (-0.209 rad)
        weathervane: belly       # belly into the wind: least force (0.454 against 0.538 V^2 N span-on) and the elevator leans
        weathervane_rate_rps: 1.0   # rad/s: a wind on the span saturates the rudder (0.84 N m at 0.4 rad) sooner than 0.5 turns away from it
        weathervane_min_accel_mps2: 0.3
  channels:                # adaptation: docs/control.md (the error-energy law, per channel)
    delta_a:               # u1: rotation about body x = about the vertical in hover (heading)
      error: {phi: 1.0, p: 0.2}
      gains: {kp: 1.1, ki: 0.011, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.011, ki: 0.00011, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002}
      gain_min: {kp: 0.55, ki: 0.0055, kd: 0.0}
      gain_max: {kp: 2.2, ki: 0.022, kd: 0.05}
      limits: [-0.4, 0.4]
      sensitivity_output: p
      sensitivity_sign: 1
    delta_e:               # u2: rotation about body y (east): tilts the thrust north/south
      error: {theta: 1.0, q: 0.133}
      gains: {kp: -2.0, ki: -0.02, kd: 0.0}
      adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.72, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 1.0, ratio_max: 2.0, rate: 0.002,
                   error_energy: {rates: {kp: 0.02, ki: 0.0002, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002}}
                   # b_0 / b_hat (the rls's q/delta_e) gives a weaker elevator its loop gain back; the error energy
                   # (1 % of the tuned kp per sample) is the error-energy law this channel had on its own before
                   # ratio_min 1: a stronger elevator (the heavier vehicle's, in more propwash) keeps its design gains
      gain_min: {kp: -2.5, ki: -0.04, kd: -0.05}   # kp at most 1.25 x tuned, ki 2 x: on half an elevator a doubled kp spends
                   # the travel the wind's trim leaves on noise and saturates (docs/decisions/2026-12-17-hover-weak-elevator.md)
      gain_max: {kp: -1.0, ki: -0.01, kd: 0.0}
      limits: [-0.4, 0.4]
      sensitivity_output: q
      sensitivity_sign: 1
    delta_t:               # u3: thrust along body x = up: altitude and climb rate
      error: {h: 1.0, u: 0.45}
      gains: {kp: 0.6, ki: 0.003, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.0, ki: 3.0e-05, kd: 0.0}, error_scale: 0.2, dead_zone: 0.05, leakage: 0.002}
      gain_min: {kp: 0.3, ki: 0.0015, kd: 0.0}
      gain_max: {kp: 1.2, ki: 0.006, kd: 0.05}
      limits: [0.0, 1.0]
      sensitivity_output: u
      sensitivity_sign: 1
    delta_r:               # u4: rotation about body z (north in hover): tilts the thrust east/west
      error: {psi: 1.0, r: 0.2}
      gains: {kp: -4.5, ki: -0.045, kd: 0.0}
      adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.145, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002,
                   error_energy: {rates: {kp: 0.045, ki: 0.00045, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002}}
                   # the weakest hover actuator: b_0 / b_hat restores its loop gain on a weaker rudder; the error energy
                   # (1 % of the tuned kp per sample, like the other hover channels) raises gains that leave large errors (a detuned start)
      gain_min: {kp: -6.0, ki: -0.06, kd: -0.05}
      gain_max: {kp: -2.0, ki: -0.02, kd: 0.0}
      limits: [-0.4, 0.4]
      sensitivity_output: r
      sensitivity_sign: 1
duration_s: 20.0
criteria:
  identification_warmup_s: 2.0
  altitude_hold_error: {threshold: 0.5, target_m: 10.0, window_s: 5.0}
  horizontal_drift: {threshold: 1.0}
  tilt_after_liftoff:       # 10 deg in calm air; in wind the lean the estimated wind needs + 8 deg, at most 25 (docs/phases.md)
    threshold: 10.0
    wind: {margin_deg: 8.0, cap_deg: 25.0, lean_coefficient_per_m: 0.3}
deviations:
  - "Table 1 state unchanged; pd = 0 is read as standing on the ground (the sim's ground plane)."
  - "Table 2 gains (u1 kp 65 ki -9 kd -9, ...) are the 'paper' preset; the default gains are tuned for this plant (docs/control.md): with Table 2 the aileron (u1) saturates at once."
  - "The paper's take-off reference is fixed at zero position; here the altitude reference climbs to 10 m (the altitude the criteria hold) at 1 m/s."
presets:
  paper:                   # Table 2 initial gains, same channel errors; bounds +-50 % around them
    identifiers: {drive: wnn}   # eqs 33-35 from the paper's network
    controller:
      channels:
        delta_a:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 65.0, ki: -9.0, kd: -9.0}
          gain_min: {kp: 32.5, ki: -13.5, kd: -13.5}
          gain_max: {kp: 97.5, ki: -4.5, kd: -4.5}
        delta_e:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 1.0, ki: 0.1, kd: 0.1}
          gain_min: {kp: 0.5, ki: 0.05, kd: 0.05}
          gain_max: {kp: 1.5, ki: 0.15, kd: 0.15}
        delta_t:
          adaptation: {law: mit, learning_rates: {kp: 0.1, ki: 0.001, kd: 0.001}}
          gains: {kp: 2.0, ki: 0.5, kd: 0.1}
          gain_min: {kp: 1.0, ki: 0.25, kd: 0.05}
          gain_max: {kp: 3.0, ki: 0.75, kd: 0.15}
        delta_r:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 0.1, ki: 0.1, kd: 0.1}
          gain_min: {kp: 0.05, ki: 0.05, kd: 0.05}
          gain_max: {kp: 0.15, ki: 0.15, kd: 0.15}
  paper_scheme:            # the shipped gains adapted by eqs 33-35 (MIT rule, Gamma = e * the wnn's
    identifiers: {drive: wnn}   # sensitivity), bounds +-50 % (docs/control.md)
    controller:
      channels:
        delta_a:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gain_min: {kp: 0.55, ki: 0.0055, kd: 0.0}
          gain_max: {kp: 1.65, ki: 0.0165, kd: 0.05}
        delta_e:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gain_min: {kp: -3.0, ki: -0.03, kd: -0.05}
          gain_max: {kp: -1.0, ki: -0.01, kd: 0.0}
        delta_t:
          adaptation: {law: mit, learning_rates: {kp: 0.1, ki: 0.001, kd: 0.001}}
          gain_min: {kp: 0.3, ki: 0.0015, kd: 0.0}
          gain_max: {kp: 0.9, ki: 0.006, kd: 0.05}
        delta_r:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gain_min: {kp: -6.0, ki: -0.06, kd: -0.05}
          gain_max: {kp: -2.0, ki: -0.02, kd: 0.0}
  certainty_equivalence:   # every surface's gains scaled by b_0 / b_hat from the rls (docs/control.md,
    # certainty equivalence); b_0: the rls's median on the nominal vehicle, light turbulence, sensor noise, seeds 0-5
    controller:
      channels:
        delta_a:
          adaptation: {law: certainty_equivalence, nominal_sensitivity: 0.7, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002}
        delta_e:
          adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.72, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002, error_energy: null}   # b_0 / b_hat only
        delta_r:
          adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.145, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002, error_energy: null}   # b_0 / b_hat only
