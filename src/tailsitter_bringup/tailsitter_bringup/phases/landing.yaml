# Landing (paper section 5.5): vertical descent on the tail from 30 m and touchdown.
# Units: m, m/s, rad, rad/s, s; throttle 0..1. Gains are the per-sample gains of eq 32
# (ki = Ki * dt, kd = Kd / dt). Channel roles in hover: docs/control.md.
phase: landing
description: Descend vertically on the tail from 30 m and touch down gently where it started
vehicle: vbat
sim:
  rate_hz: 100.0
initial_state:           # Table 5
  pn: 0.0
  pe: 0.0
  pd: -30.0
  u: 5.0
  v: 0.0
  w: 0.0
  p: 0.0
  q: 0.0
  r: 0.0
  phi: 0.0
  theta: 1.5707963267948966   # pi/2: on the tail, body x up
  psi: 0.0
  notes: >-
    Table 5 prints Pn = 30; the text says altitude 30 m, so pn = 0 and pd = -30. u = 5 m/s is
    kept as printed: along body x, which points up at theta = 90 deg, so the vehicle starts
    climbing at 5 m/s and the controller must first stop the climb.
initial_command: trim_hover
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
    filter_s: 0.3           # s, the observer's double pole
    hover_drag_per_mass_per_m: 0.3   # 1/m: 0.454 N/(m/s)^2 on the belly (Plant.forces_moments) / 1.5 kg
  guidance:
    kind: landing
    descent_rate_mps: 0.8   # m/s above the flare: touchdown at 50 s in calm air, 30 s of the 80 left for the touchdown hold to wait
    flare_altitude_m: 3.0
    touchdown_rate_mps: 0.3
    climb_accel_mps2: 2.0   # also brings Table 5's 5 m/s climb to a stop in 2.5 s (3.0: seed 13 lost attitude at low thrust)
    motor_cut_altitude_m: 0.0   # throttle cut on ground contact ...
    motor_cut_confirm_steps: 5  # ... seen on 5 consecutive steps (0.05 s)
    upright_altitude_m: 0.4     # m: in the last 1.3 s before contact (0.3 m/s) ...
    upright_max_tilt_rad: 0.14  # ... lean at most 0.14 rad (8 deg): touch down nearly upright (tilt < 10 deg)
    upright_rate_rps: 0.15      # rad/s: in a strong wind the stand-up starts higher, to take its lean off in time
                                # (moderate, seeds 0-99: 13 crashes; 20 at 0.25 rad/s; 46 standing up from 0.4 m only)
    touchdown_hold:             # the last 1.5 m wait until the vehicle is steady over the pad (docs/control.md)
      altitude_m: 1.5           # m: below it the descent goes on only while steady ...
      max_wind_lean_rad: 0.2    # ... the estimated wind taking at most 0.2 rad of lean (about 2.6 m/s on the belly) ...
      max_offset_m: 0.3         # ... within 0.3 m of the hold point ...
      steady_s: 1.0             # ... for 1 s; otherwise it hovers where it is
      max_wait_s: 5.0           # s: after 5 s of waiting a wind that does not ease holds it only ...
      max_wind_lean_after_wait_rad: 0.3   # ... above 0.3 rad of lean (about 3.2 m/s): seed 28 waited 30 s in 3-4.5 m/s
    outer:
      max_tilt_rad: 0.6    # rad: leans into sustained gusts (the landing has no tilt criterion before contact;
                           # 0.5: 7 of the 12 light-turbulence drift misses of seeds 0-99 more)
      heading_rad: 0.0     # start heading; then the weathervane
      wind:
        lean_margin_rad: 0.1     # rad: sets the LQR's lean weight (the lean limit stays 0.6 rad)
        drift_scale_m: 0.3       # m: kp_pos 3.27 /s^2, kd_pos 2.56 /s (LQR)
        max_lean_rad: 0.6
        weathervane: belly       # belly into the wind: the elevator, not the weak rudder, leans
        weathervane_rate_rps: 1.0   # rad/s: a wind on the span saturates the rudder (0.84 N m at 0.4 rad) sooner than 0.5 turns away from it
        weathervane_min_accel_mps2: 0.3
  channels:                # adaptation: docs/control.md (the error-energy law, per channel)
    delta_a:               # u1: rotation about body x = about the vertical in hover (heading)
      error: {phi: 1.0, p: 0.2}
      gains: {kp: 1.1, ki: 0.011, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.011, ki: 0.00011, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002}
      gain_min: {kp: 0.55, ki: 0.0055, kd: 0.0}
      gain_max: {kp: 1.65, ki: 0.0165, kd: 0.05}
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
      gain_min: {kp: -2.5, ki: -0.03, kd: -0.05}   # kp at most 1.25 x tuned: on half an elevator more kp spends the
                   # travel the wind's trim leaves on noise (docs/decisions/2026-12-17-hover-weak-elevator.md)
      gain_max: {kp: -1.0, ki: -0.01, kd: 0.0}
      limits: [-0.4, 0.4]
      sensitivity_output: q
      sensitivity_sign: 1
    delta_t:               # u3: thrust along body x = up: altitude and climb rate
      error: {h: 1.0, u: 0.45}
      gains: {kp: 0.6, ki: 0.003, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.0, ki: 3.0e-05, kd: 0.0}, error_scale: 0.2, dead_zone: 0.05, leakage: 0.002}
      gain_min: {kp: 0.3, ki: 0.0015, kd: 0.0}
      gain_max: {kp: 0.9, ki: 0.0045, kd: 0.05}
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
duration_s: 80.0
criteria:
  identification_warmup_s: 2.0
  touchdown_vertical_speed: {threshold: 0.5}
  touchdown_tilt: {threshold: 10.0}
  horizontal_drift: {threshold: 1.0}
  bounce_height: {threshold: 0.01}
deviations:
  - "Table 5 Pn = 30 is read as 30 m altitude (pn = 0, pd = -30 m NED), as the text says."
  - "Table 5 u = 5 m/s kept as printed: a 5 m/s climb along body x (up) at the start."
  - "Table 6 gains (u1 kp -3.5 ki -0.01 kd -0.001, ...) are the 'paper' preset; the default gains are tuned for this plant (docs/control.md)."
  - "The descent profile (0.8 m/s, slowing to 0.3 m/s below 3 m), the wait over the pad below 1.5 m until steady, and the motor cut on contact are ours; the paper gives no landing reference."
  - "The vehicle stands up (lean <= 0.14 rad) below 0.4 m, higher in a strong wind, for the touchdown: ours."
  - "The hover heading is steered (the weathervane turns the belly into the estimated wind, docs/control.md); ours, the paper gives no heading reference."
presets:
  paper:                   # Table 6 initial gains, same channel errors; bounds +-50 % around them
    identifiers: {drive: wnn}   # eqs 33-35 from the paper's network
    controller:
      channels:
        delta_a:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: -3.5, ki: -0.01, kd: -0.001}
          gain_min: {kp: -5.25, ki: -0.015, kd: -0.0015}
          gain_max: {kp: -1.75, ki: -0.005, kd: -0.0005}
        delta_e:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 1.0, ki: 0.1, kd: 0.1}
          gain_min: {kp: 0.5, ki: 0.05, kd: 0.05}
          gain_max: {kp: 1.5, ki: 0.15, kd: 0.15}
        delta_t:
          adaptation: {law: mit, learning_rates: {kp: 0.1, ki: 0.001, kd: 0.001}}
          gains: {kp: 1.0, ki: 0.09, kd: 1.0}
          gain_min: {kp: 0.5, ki: 0.045, kd: 0.5}
          gain_max: {kp: 1.5, ki: 0.135, kd: 1.5}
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
