# Gains of the example fixed-gain PID controller (examples/fixed_pid_controller/controller.py).
# Units: rad, m, m/s, s; throttle 0..1. The setpoints (airspeed, trim pitch) come from the
# phase file's controller.guidance; altitude and heading are held where the flight starts.
#
# Each channel: u = u(-1) + kp e + ki integral(e dt) + kd de/dt (kp per error unit, ki per
# error unit and second, kd in seconds), limited to `limits` (the integral stops growing
# while the command is limited), with the error
#   delta_a: phi_ref - phi - rate_weight * p          (roll)
#   delta_e: theta_ref - theta - rate_weight * q      (pitch)
#   delta_t: Va_ref - Va + altitude_weight * (h_ref - h)   (airspeed and energy)
#   delta_r: wrap(psi_ref - psi) - rate_weight * r    (heading)
# and the references of the outer loops
#   theta_ref = theta_trim + limit(kp_h (h_ref - h) - kd_h dh/dt - kp_Va (Va_ref - Va), max_pitch_offset_rad),
#               at most theta + max_alpha_rad - alpha (alpha from the air data: a stall limiter)
#   phi_ref = limit(kp_psi wrap(psi_ref - psi), max_bank_rad)
outer:
  kp_h: 0.3                 # rad of pitch per m of altitude error
  kd_h: 0.15                # rad of pitch per m/s of climb rate
  kp_Va: 0.15               # rad of nose-down per m/s of airspeed deficit
  max_pitch_offset_rad: 0.3
  max_alpha_rad: 0.12       # below 7 deg (the wing stalls at 11.5)
  kp_psi: 0.5               # rad of bank per rad of heading error
  max_bank_rad: 0.3
channels:
  delta_a: {kp: 1.1, ki: 1.1, kd: 0.0, rate_weight: 0.2, limits: [-0.4, 0.4]}
  delta_e: {kp: -5.0, ki: -5.0, kd: 0.0, rate_weight: 0.03, limits: [-0.4, 0.4]}
  delta_t: {kp: 2.0, ki: 2.0, kd: 0.0, altitude_weight: 0.4, limits: [0.0, 1.0]}
  delta_r: {kp: -3.5, ki: -3.5, kd: 0.0, rate_weight: 0.25, limits: [-0.4, 0.4]}
