# Cruise (paper section 5.4): straight and level at 7.2 m/s, holding altitude and heading.
# Units: m, m/s, rad, rad/s, s; throttle 0..1. Gains are the per-sample gains of eq 32
# (ki = Ki * dt, kd = Kd / dt). Channel roles: docs/control.md.
phase: cruise
description: Hold 7.2 m/s, 10 m altitude and the initial heading for 30 s
vehicle: vbat
sim:
  rate_hz: 100.0
initial_state:           # Table 3
  pn: 0.0
  pe: 0.0
  pd: -10.0
  u: 7.2
  v: 0.0
  w: 0.0
  p: 0.0
  q: 0.0
  r: 0.0
  phi: 0.0
  theta: 0.0
  psi: 0.0
  velocity_relative_to: air   # u = 7.2 m/s is the airspeed: the vehicle has been cruising in the air mass
  notes: >-
    Table 3 with Pd = 10 read as 10 m altitude (pd = -10 in NED). w = 0 and theta = 0 as
    printed, i.e. alpha = 0 instead of the text's 1.386 deg trim: the run starts slightly off
    trim and the controller settles it.
initial_command: trim_level   # level trim of the plant at the initial speed (7.2 m/s)
identifiers:
  drive: rls               # its sensitivity has the plant's sign and magnitude in turbulence: the
  run:                     # certainty-equivalence channels scale by it (docs/control.md)
    wnn: {}
    rls: {}
controller:
  dt_s: 0.01
  airspeed_filter_s: 0.02   # s, the complementary filter's (used only without air_data)
  air_data:                 # the airspeed: pitot and vanes fused with the IMU's specific force (docs/control.md)
    vehicle: vbat             # whose force model (eq 13, B&M 4.9-4.11) reads the specific force
    pitot_noise_mps: 0.2      # the sensors' noise per sample (the sim's sensor model)
    vane_noise_rad: 0.02
    accel_noise_mps2: 0.05
    gust_rate_mps_per_sqrt_s: [0.68, 0.68, 0.9]   # sigma sqrt(2 V / L) of light Dryden turbulence at 10 m, 7.2 m/s (u, v; w)
    scale_drift_per_sqrt_s: 0.01   # the mass and thrust scales drift 0.01 per sqrt(s): the pitot holds them
    initial_scale_sigma: 0.1       # 1 sigma of the scales at the start
    fault_window_s: 0.1            # the pitot's innovation low-passed over 0.1 s ...
    fault_threshold_sigma: 3.0     # ... beyond 3 of its sigma: the vehicle is not the model any more (a thrust loss) ...
    fault_scale_rate_per_sqrt_s: 1.0   # ... and the scales may move at 1 per sqrt(s) until the pitot agrees
  sensitivity_clip: 10.0
  guidance:
    kind: cruise_tecs       # total-energy control: the pitch flies the energy balance, the throttle the total
    airspeed_mps: 7.2
    theta_trim_rad: 0.02419   # level trim alpha at 7.2 m/s (tailsitter_sim.trim_level): 1.386 deg
    speed_weight: 1.3         # w: balance error (2 - w) h_err - w kinetic_err (1: alike; 0.81 is the former loop's)
    kp_balance: 0.5           # rad per m of energy-balance error
    kd_balance: 0.2           # rad s/m on the climb rate
    ki_speed: 0.05            # rad per m/s per s: the speed integrator (the mean surplus into height; docs/control.md)
    max_speed_integral_rad: 0.1
    max_pitch_offset_rad: 0.3   # a 1 m/s downdraft needs 0.14 rad; the stall limiter guards alpha
    pitch_filter_s: 0.1       # s, low-pass of the pitch offset: the stiff pitch loop gets a smooth reference
    max_alpha_rad: 0.12       # stall limiter on the vane's alpha: below 7 deg (stall 11.5)
    kp_psi: 0.5               # rad of bank per rad of heading error
    max_bank_rad: 0.3
  channels:                # adaptation: docs/control.md (the error-energy law, per channel)
    delta_a:               # u1: roll
      error: {phi: 1.0, p: 0.2}
      gains: {kp: 1.1, ki: 0.011, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.022, ki: 0.00022, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002}
      gain_min: {kp: 0.55, ki: 0.0055, kd: 0.0}
      gain_max: {kp: 2.2, ki: 0.022, kd: 0.05}
      limits: [-0.4, 0.4]
      sensitivity_output: p
      sensitivity_sign: 1
      zero_error_history: true   # act on the initial (gust) error at once, not only through ki
    delta_e:               # u2: pitch (reference from the altitude loop); stiff against the gusts' alpha
      error: {theta: 1.0, q: 0.03}   # the airframe damps pitch itself (M_q = -19.5 /s): zeta 0.8 with this
      gains: {kp: -5.0, ki: -0.05, kd: 0.0}
      adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.62, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002,
                   error_energy: {rates: {kp: 0.1, ki: 0.001, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002,
                                  stall_guard: {margin_rad: 0.07, smoothing: 0.00333, warmup_samples: 500}}}
      # the design gains' error energy holds while the wing's mean alpha (3 s low-pass: a 1 s one lets the heavy
      # wing's gusts through) is within 0.07 rad of the stall limiter, and for the first 5 s: there the pitch
      # error is the vane's alpha (docs/control.md, the stall guard)
      gain_min: {kp: -7.5, ki: -0.125, kd: -0.05}
      # ki may reach 2.5 times the tuned (b_0 / b_hat 2 on half an elevator, and the error energy on top),
      # kp 1.5 times only: a stiffer kp follows the vane's noise (docs/control.md, certainty equivalence)
      gain_max: {kp: -2.5, ki: -0.025, kd: 0.0}
      limits: [-0.4, 0.4]
      sensitivity_output: q
      sensitivity_sign: 1
      zero_error_history: true   # act on the initial (gust) error at once, not only through ki
    delta_t:               # u3: TECS's total energy E (m) plus the airspeed (the fastest speed actuator)
      error: {E: 0.4, Va: 0.7}   # = Va 0.99 + h 0.4 (E = h_err + 0.73 Va_err); E alone (1.36): Va RMS 0.25-0.27 on every seed
      gains: {kp: 2.0, ki: 0.02, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.02, ki: 0.0002, kd: 0.0}, error_scale: 0.2, dead_zone: 0.05, leakage: 0.002}
      # error energy (rates 1 % of kp and ki per sample; error in m of energy and m/s): larger energy errors
      # (a heavier vehicle, a weaker elevator) raise the throttle's gains; held while it sits on 0 or 1
      gain_min: {kp: 1.0, ki: 0.01, kd: 0.0}
      gain_max: {kp: 3.0, ki: 0.03, kd: 0.05}
      limits: [0.0, 1.0]
      sensitivity_output: u
      sensitivity_sign: 1
      zero_error_history: true   # act on the initial (gust) error at once, not only through ki
      windup_memory_s: 0.5   # s: the throttle touches 0 in gusts; a clipped memory would bias Va high (too fast)
    delta_r:               # u4: yaw (heading), stiff against the sideslip gusts' weathercocking
      error: {psi: 1.0, r: 0.25}
      gains: {kp: -3.5, ki: -0.035, kd: 0.0}
      adaptation: {law: lyapunov, rates: {kp: 0.07, ki: 0.0007, kd: 0.0}, error_scale: 0.05, dead_zone: 0.01, leakage: 0.002}
      gain_min: {kp: -7.0, ki: -0.07, kd: -0.05}
      gain_max: {kp: -1.75, ki: -0.0175, kd: 0.0}
      limits: [-0.4, 0.4]
      sensitivity_output: r
      sensitivity_sign: 1
      zero_error_history: true   # act on the initial (gust) error at once, not only through ki
duration_s: 30.0
criteria:
  identification_warmup_s: 2.0
  rms_airspeed_error: {threshold: 0.2}
  rms_altitude_error: {threshold: 0.5}
  rms_roll_error: {threshold: 0.05}
  rms_pitch_error: {threshold: 0.05}
  rms_yaw_error: {threshold: 0.05}
deviations:
  - "Table 3 Pd = 10 is read as 10 m altitude (pd = -10 m NED), as the text says."
  - "Table 3 w = 0, theta = 0 kept as printed (alpha = 0, not the text's 1.386 deg trim)."
  - "Table 3 u = 7.2 m/s is read as the airspeed at t = 0 (velocity_relative_to: air): in turbulence the vehicle starts cruising in the air mass, not 1-3 m/s off its airspeed."
  - "Table 4 gains are the 'paper' preset; the default gains are tuned for this plant (docs/control.md)."
presets:
  paper:                   # Table 4 initial gains, same channel errors; bounds +-50 % around them
    identifiers: {drive: wnn}   # eqs 33-35 from the paper's network
    controller:
      channels:
        delta_a:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 0.1, ki: 0.01, kd: 0.12}
          gain_min: {kp: 0.05, ki: 0.005, kd: 0.06}
          gain_max: {kp: 0.15, ki: 0.015, kd: 0.18}
        delta_e:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 0.0001, ki: 0.0000001, kd: 0.00001}
          gain_min: {kp: 0.00005, ki: 0.00000005, kd: 0.000005}
          gain_max: {kp: 0.00015, ki: 0.00000015, kd: 0.000015}
        delta_t:
          adaptation: {law: mit, learning_rates: {kp: 0.1, ki: 0.001, kd: 0.001}}
          gains: {kp: 0.5, ki: 0.05, kd: 0.15}
          gain_min: {kp: 0.25, ki: 0.025, kd: 0.075}
          gain_max: {kp: 0.75, ki: 0.075, kd: 0.225}
        delta_r:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gains: {kp: 0.0001, ki: 0.0000001, kd: 0.000001}
          gain_min: {kp: 0.00005, ki: 0.00000005, kd: 0.0000005}
          gain_max: {kp: 0.00015, ki: 0.00000015, kd: 0.0000015}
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
          gain_min: {kp: -7.5, ki: -0.075, kd: -0.05}
          gain_max: {kp: -2.5, ki: -0.025, kd: 0.0}
        delta_t:
          adaptation: {law: mit, learning_rates: {kp: 0.1, ki: 0.001, kd: 0.001}}
          gain_min: {kp: 1.0, ki: 0.01, kd: 0.0}
          gain_max: {kp: 3.0, ki: 0.03, kd: 0.05}
        delta_r:
          adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}
          gain_min: {kp: -5.25, ki: -0.0525, kd: -0.05}
          gain_max: {kp: -1.75, ki: -0.0175, kd: 0.0}
  certainty_equivalence:   # every surface's gains scaled by b_0 / b_hat from the rls (docs/control.md,
    # certainty equivalence); b_0: the rls's median on the nominal vehicle, light turbulence, sensor noise, seeds 0-5
    controller:
      channels:
        delta_e:
          adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.62, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002, error_energy: null}   # b_0 / b_hat only
        delta_r:
          adaptation: {law: certainty_equivalence, nominal_sensitivity: -0.28, smoothing: 0.01, dead_zone: 0.005, warmup_samples: 200, ratio_min: 0.5, ratio_max: 2.0, rate: 0.002}
