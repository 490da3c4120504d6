# The full VTOL mission: vertical take-off from the pad to 10 m, front transition heading
# north, a waypoint route in level flight (a 180 m leg north, a 180+ deg turn at the bank
# limit, the leg back to the pad), back transition before the pad, hover back over it,
# descent and touchdown on it. The paper flies take-off, cruise and landing separately and
# leaves the transitions for future work (section 5); the modes and their conditions follow
# PX4's tail-sitter VTOL (docs/control.md, "The mission"). Units: m, m/s, rad, rad/s, s;
# throttle 0..1. Gains are the per-sample gains of eq 32.
phase: mission
description: Take off, transition, fly the route, transition back and land on the pad
vehicle: vbat
sim:
  rate_hz: 100.0
initial_state:           # standing on the pad at the origin (Table 1's take-off state)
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
  notes: Table 1's take-off state; pd = 0 is the ground, the pad is at the origin.
initial_command: trim_hover
identifiers:               # the single phases': the rls drives the adaptation, the wnn runs beside it
  drive: rls
  run:
    wnn: {}
    rls: {}
controller:
  dt_s: 0.01
  airspeed_filter_s: 0.02   # s, wind-along-path low-pass of the pitot airspeed (cruise.yaml's; docs/control.md)
  sensitivity_clip: 10.0
  wind:                     # the hover modes' estimator: the lean it takes to hold position (takeoff.yaml's before its 0.17 s)
    source: hover_force
    filter_s: 0.3
    hover_drag_per_mass_per_m: 0.3
  guidance:
    kind: mission
    pad: {pn: 0.0, pe: 0.0, h_m: 0.0}
    takeoff:
      channels: default         # takeoff.yaml's channels (controller.channels)
      timeout_s: 40.0
      altitude_tolerance_m: 0.5   # m: light turbulence moves the hover by a few tenths
      speed_tolerance_mps: 0.8
      settle_s: 1.0
      guidance:                 # takeoff.yaml's guidance before its elevator trim and 23.5 deg limit (docs/control.md)
        kind: takeoff
        target_altitude_m: 10.0
        climb_rate_mps: 1.0
        climb_accel_mps2: 0.5
        outer:
          max_tilt_rad: 0.15
          heading_rad: 0.0      # belly north at the start; then the weathervane
          wind: &hover_wind     # takeoff.yaml's wind-aware hover: LQR position gains, wind lean, weathervane
            lean_margin_rad: 0.1
            drift_scale_m: 0.3
            max_lean_rad: 0.384
            weathervane: belly
            weathervane_rate_rps: 0.5
            weathervane_min_accel_mps2: 0.3
    front_transition:
      channels: transition
      wind: {source: air_data, filter_s: 1.0}   # the wing's estimator from here on (cruise); the transitions do not use it
      timeout_s: 10.0             # s, PX4 VT_TRANS_TIMEOUT-like: then back to hover, mission failed
      transition_airspeed_mps: 7.0   # m/s, PX4 VT_ARSP_TRANS-like (stall 5.3 m/s)
      max_altitude_loss_m: 3.0    # m below the start: quad-chute
      min_duration_s: 2.0         # s, PX4 VT_TRANS_MIN_TM-like
      max_alpha_rad: 0.12         # ... and the wing flies: the vane's alpha at most the cruise's stall limit
      guidance:
        kind: front_transition
        pitch_over_s: 6.0         # s, PX4 VT_F_TRANS_DUR-like
        end_pitch_rad: 0.05        # rad: 0.15 left a sinking wing stalled (alpha = theta - gamma) at the end in gusts
        heading_rad: 0.0          # north
        lateral_kp: 0.1           # rad/m: holds the line through the start ...
        lateral_kd: 0.2           # rad s/m
        max_lateral_tilt_rad: 0.2
    fixed_wing:
      channels: fixed_wing
      wind: {source: air_data, filter_s: 1.0}
      timeout_s: 120.0
      max_altitude_loss_m: 3.0
      guidance:                   # cruise.yaml's total-energy control on the route
        kind: route
        altitude_m: 10.0
        airspeed_mps: 7.2
        theta_trim_rad: 0.02419
        speed_weight: 1.3
        kp_balance: 0.5
        kd_balance: 0.2
        max_pitch_offset_rad: 0.3
        pitch_filter_s: 0.1
        max_alpha_rad: 0.12
        l1_distance_m: 20.0
        max_bank_rad: 0.35        # 0.35 rad: tightest turn V^2 / (g tan 0.35) = 14.5 m at 7.2 m/s
        max_yaw_lead_rad: 0.2
        waypoints:
          - {pn: 0.0, pe: 0.0}
          - {pn: 180.0, pe: 0.0, turn_radius_m: 30.0}
          - {pn: 180.0, pe: 80.0, turn_radius_m: 30.0}
          - {pn: 0.0, pe: 0.0}   # the pad: the back transition starts before it
    back_transition:
      channels: transition
      wind: {source: air_data, filter_s: 1.0}
      timeout_s: 8.0              # s, PX4 VT_B_TRANS_DUR-like: ends the back transition (no abort)
      deceleration_mps2: 1.0      # m/s^2: starts Vg^2 / (2 * 1.0) before the pad, Vg the ground speed (PX4 VT_B_DEC_MSS)
      margin_m: 0.0
      exit_ground_speed_mps: 1.5     # m/s: in light turbulence the hover's own ground speed reaches 1 m/s
      max_altitude_loss_m: 3.0
      throttle_from_hover_trim: 0.7   # the thrust hand-over: the throttle starts at 0.7 x the hover trim at least. From the
                                      # level-flight throttle alone (0 after a gust) the altitude loop took 0.8 s to reach
                                      # hover thrust (light seeds 1, 9, 48 lost 1.01-1.08 m); from the full trim seed 0 climbed 1.37 m
      guidance:
        kind: back_transition
        pitch_up_s: 2.0           # s: light turbulence, seeds 1, 2: 3 s lost 1.13-1.15 m, 4.5 s 1.96 m (lift gone before the thrust is up)
        brake_pitch_rad: 0.2
        lateral_kp: 0.1
        lateral_kd: 0.2
        max_lateral_tilt_rad: 0.2
    hover:
      channels: default
      timeout_s: 40.0
      capture_radius_m: 0.5       # the landing then holds the pad itself
      speed_tolerance_mps: 0.5
      settle_s: 1.0
      guidance:
        kind: hover
        approach_speed_mps: 1.5
        climb_rate_mps: 1.0
        climb_accel_mps2: 0.5
        outer: {max_tilt_rad: 0.3, heading_rad: 0.0, wind: *hover_wind}  # heading: the belly's at the entry
    landing:
      channels: landing
      timeout_s: 60.0
      guidance:                   # landing.yaml's guidance, over the pad, but for the final descent rate
        kind: landing
        descent_rate_mps: 0.5
        flare_altitude_m: 3.0
        touchdown_rate_mps: 0.4   # m/s: at 0.3 (landing.yaml's) 7 of 100 light-turbulence seeds touched down > 1 m off the pad
        climb_accel_mps2: 2.0
        motor_cut_altitude_m: 0.0
        motor_cut_confirm_steps: 5
        upright_altitude_m: 0.4
        upright_max_tilt_rad: 0.14
        upright_rate_rps: 0.15
        outer:
          max_tilt_rad: 0.6
          heading_rad: 0.0        # the belly's at the entry; then the weathervane
          wind:
            lean_margin_rad: 0.1
            drift_scale_m: 0.3
            max_lean_rad: 0.6
            weathervane: belly
            weathervane_rate_rps: 0.5
            weathervane_min_accel_mps2: 0.3
    abort:
      channels: default
      guidance:
        kind: hover
        approach_speed_mps: 1.0
        climb_rate_mps: 1.0
        climb_accel_mps2: 0.5
        outer: {max_tilt_rad: 0.3, heading_rad: 0.0, wind: *hover_wind}  # heading: the belly's at the entry
  channels: {from_phase: takeoff}   # the hover set: takeoff.yaml's channels, gains and adaptation (flight/config.py)
  channel_sets:
    landing: {from_phase: landing}     # landing.yaml's channels
    fixed_wing: {from_phase: cruise}   # cruise.yaml's (the throttle tracks TECS's total energy E)
    transition:            # the mission's own: hover attitude gains, the throttle on the climb rate hdot; not adapted:
                           # the effectiveness changes with the airspeed within seconds (no one b_0), and the MIT rule
                           # on the rls's sensitivity ran the gains to their bounds (docs/control.md, "The mission")
      delta_a:               # u1: rotation about body x = about the vertical in hover (heading)
        error: {phi: 1.0, p: 0.2}
        gains: {kp: 1.1, ki: 0.011, kd: 0.0}
        adaptation: {law: none}
        gain_min: {kp: 0.55, ki: 0.0055, kd: 0.0}
        gain_max: {kp: 1.65, ki: 0.0165, kd: 0.05}
        limits: [-0.4, 0.4]
        sensitivity_output: p
        sensitivity_sign: 1
      delta_e:               # u2: rotation about body y (east): tilts the thrust north/south
        error: {theta: 1.0, q: 0.133}
        gains: {kp: -2.0, ki: -0.02, kd: 0.0}
        adaptation: {law: none}
        gain_min: {kp: -3.0, ki: -0.03, kd: -0.05}
        gain_max: {kp: -1.0, ki: -0.01, kd: 0.0}
        limits: [-0.4, 0.4]
        sensitivity_output: q
        sensitivity_sign: 1
      delta_t:               # u3: thrust along body x = up: altitude and climb rate
        error: {h: 1.0, hdot: 0.45}
        gains: {kp: 0.6, ki: 0.003, kd: 0.0}
        adaptation: {law: none}
        gain_min: {kp: 0.3, ki: 0.0015, kd: 0.0}
        gain_max: {kp: 0.9, ki: 0.006, kd: 0.05}
        limits: [0.0, 1.0]
        sensitivity_output: u
        sensitivity_sign: 1
      delta_r:               # u4: rotation about body z (north in hover): tilts the thrust east/west
        error: {psi: 1.0, r: 0.2}
        gains: {kp: -4.5, ki: -0.045, kd: 0.0}
        adaptation: {law: none}
        gain_min: {kp: -6.0, ki: -0.06, kd: -0.05}
        gain_max: {kp: -2.0, ki: -0.02, kd: 0.0}
        limits: [-0.4, 0.4]
        sensitivity_output: r
        sensitivity_sign: 1
duration_s: 150.0
criteria:
  identification_warmup_s: 2.0
  front_transition_altitude_loss: {threshold: 1.0}   # m below the altitude at its start
  back_transition_altitude_loss: {threshold: 1.0}
  transition_min_height: {minimum: 5.0}              # m above the ground, over both transitions
  front_transition_duration: {threshold: 10.0}       # s: guidance.front_transition.timeout_s
  back_transition_duration: {threshold: 8.5}         # s: its timeout_s 8 ends it normally (PX4 VT_B_TRANS_DUR); fails a mode that never ended
  leg_cross_track_rms: {threshold: 1.0, settle_s: 5.0}   # m, straight legs, from 5 s after each leg's start
  landing_distance_from_pad: {threshold: 1.0}        # m at touchdown
  touchdown_vertical_speed: {threshold: 0.5}
  touchdown_tilt: {threshold: 10.0}
  no_abort: {threshold: 1.0}
deviations:
  - "The paper has no mission: it flies take-off, cruise and landing separately and leaves the transitions for future work."
presets:                   # a from_phase channel set takes its phase's preset of the same name
  paper_scheme:            # the shipped gains adapted by eqs 33-35 (MIT rule, Gamma = e * the wnn's sensitivity,
    identifiers: {drive: wnn}   # drive: wnn), bounds +-50 %: each set its phase's paper_scheme, the transitions' here
    controller:
      channel_sets:
        transition:
          delta_a: {adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}}
          delta_e: {adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}}
          delta_t: {adaptation: {law: mit, learning_rates: {kp: 0.1, ki: 0.001, kd: 0.001}}}
          delta_r: {adaptation: {law: mit, learning_rates: {kp: 1.0, ki: 0.01, kd: 0.01}}}
  certainty_equivalence: {}     # each set its phase's certainty_equivalence preset (docs/control.md); the transitions not adapted
