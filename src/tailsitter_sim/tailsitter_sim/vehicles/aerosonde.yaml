# Aerosonde of Beard & McLain's companion Python simulator (Small Unmanned Aircraft, 2012),
# with the first-edition propeller of eq 13 and no tail-sitter extensions: with this file the
# plant is exactly the book's model (the cross-check of the equations). Provenance:
# docs/vehicle.md. Units in the comments; coefficients are dimensionless, per rad.
name: aerosonde
description: Beard & McLain Aerosonde, first-edition propeller (cross-check vehicle)
physical:
  mass: 11.0        # kg
  gravity: 9.81     # m/s^2
  rho: 1.2682       # kg/m^3
  Jx: 0.8244        # kg m^2
  Jy: 1.135         # kg m^2
  Jz: 1.759         # kg m^2
  Jxz: 0.1204       # kg m^2
geometry:
  S: 0.55           # m^2
  b: 2.8956         # m
  c: 0.18994        # m
aerodynamics:
  e: 0.9            # Oswald efficiency
  M: 50.0           # 1/rad, sigmoid transition rate
  alpha0: 0.47      # rad, sigmoid stall angle
  C_L0: 0.23
  C_La: 5.61
  C_Lq: 7.95
  C_Lde: 0.13
  C_Dp: 0.0
  C_Dq: 0.0
  C_Dde: 0.0135
  C_m0: 0.0135
  C_ma: -2.74
  C_mq: -38.21
  C_mde: -0.99
  C_Y0: 0.0
  C_Yb: -0.98
  C_Yp: 0.0
  C_Yr: 0.0
  C_Yda: 0.075
  C_Ydr: 0.19
  C_l0: 0.0
  C_lb: -0.13
  C_lp: -0.51
  C_lr: 0.25
  C_lda: 0.17
  C_ldr: 0.0024
  C_n0: 0.0
  C_nb: 0.073
  C_np: 0.069
  C_nr: -0.095
  C_nda: -0.011
  C_ndr: -0.069
propeller:
  S_prop: 0.2027    # m^2
  C_prop: 1.0
  k_motor: 80.0     # m/s
  k_Tp: 0.0         # N m s^2/rad^2
  k_Omega: 0.0      # rad/s
tailsitter: null    # conventional airframe: no slipstream surfaces, book drag polar
actuators:
  delta_a_max: 0.5236   # rad (30 deg, assumed)
  delta_e_max: 0.5236   # rad
  delta_r_max: 0.5236   # rad
ground:
  max_touchdown_speed: 1.0   # m/s vertical (assumed)
  max_tilt: 0.35             # rad of body x from vertical (assumed; it is no tail-sitter)
