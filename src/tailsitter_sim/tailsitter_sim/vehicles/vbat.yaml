# V-bat-like small ducted-fan tail-sitter. The paper takes its coefficients from Edwards (2014)
# but prints none, and none are public: this is a consistent vehicle built so that its level
# trim is the paper's (Va = 7.2 m/s at alpha = 1.386 deg). Every number is sourced in
# docs/vehicle.md (public fact, derived, or assumed). Units in the comments; coefficients are
# dimensionless, per rad.
name: vbat
description: Small ducted-fan tail-sitter (V-bat-like), level trim 7.2 m/s at 1.386 deg
physical:
  mass: 1.5         # kg
  gravity: 9.81     # m/s^2
  rho: 1.225        # kg/m^3, ISA sea level
  Jx: 0.090         # kg m^2, component build-up (docs/vehicle.md)
  Jy: 0.065         # kg m^2
  Jz: 0.149         # kg m^2
  Jxz: 0.003        # kg m^2
geometry:
  S: 0.60           # m^2
  b: 1.50           # m
  c: 0.40           # m
aerodynamics:
  e: 0.8            # Oswald efficiency
  M: 50.0           # 1/rad, sigmoid transition rate
  alpha0: 0.20      # rad, sigmoid stall angle
  C_L0: 0.674399 # derived: puts the 7.2 m/s level trim at alpha = 1.386 deg
  C_La: 3.8
  C_Lq: 3.5
  C_Lde: 0.35
  C_Dp: 0.035
  C_Dq: 0.0
  C_Dde: 0.01
  C_m0: 0.02
  C_ma: -0.6
  C_mq: -6.0
  C_mde: -0.5
  C_Y0: 0.0
  C_Yb: -0.5
  C_Yp: 0.0
  C_Yr: 0.0
  C_Yda: 0.0
  C_Ydr: 0.15
  C_l0: 0.0
  C_lb: -0.06
  C_lp: -0.40
  C_lr: 0.12
  C_lda: 0.15
  C_ldr: 0.004
  C_n0: 0.0
  C_nb: 0.07
  C_np: -0.04
  C_nr: -0.12
  C_nda: -0.005
  C_ndr: -0.06
propeller:
  S_prop: 0.038     # m^2, duct exit of 0.22 m diameter
  C_prop: 1.0
  k_motor: 34.0     # m/s, exit speed at full throttle (thrust-to-weight 1.83)
  k_Tp: 4.7e-8      # N m s^2/rad^2, residual torque behind the duct's stator vanes
  k_Omega: 1400.0   # rad/s at full throttle
tailsitter:
  slipstream:
    enabled: true
    A_prop: 0.038          # m^2, actuator disc = duct exit
    surface_fraction: 0.1  # share of the surface terms bathed in the duct's wake
  high_alpha_drag:
    enabled: true
    C_D90: 1.2             # flat-plate drag at 90 deg, low aspect ratio
  high_alpha_moment:
    enabled: true
    C_m90: -0.5            # pitching moment at 90 deg: C_D90 on mid-chord, 0.41 c behind the CG
actuators:
  delta_a_max: 0.4   # rad
  delta_e_max: 0.4   # rad
  delta_r_max: 0.4   # rad
ground:
  max_touchdown_speed: 1.5   # m/s vertical; faster is a crash
  max_tilt: 0.35             # rad (20 deg) of body x from vertical; more is a crash
