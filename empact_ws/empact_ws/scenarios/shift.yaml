# Ratio tracking, thesis §6.4.1 (Figure 6.10): up-shift 0.5 → 2.0 at ẋ_p,ref = +4 mm/s and back at
# −2 mm/s, constant load T_S2 = −50 N·m, ω_p = 200 rad/s (drive-motor PI ≈ 1 Hz), slip reference
# 1.8 % at r_g 0.5, 0.8 % at 1 and 2, linear in between.
name: shift
description: "0.5 → 2.0 at +4 mm/s and back at −2 mm/s, T_S2 −50 N·m, ω_p 200 rad/s (§6.4.1)"
config: rig-p2
duration_s: 17.0
seed: 0
initial: {r_g: 0.5, omega_p: 200.0, T_ms: auto, T_load: -50.0, tc_locked: true}
source:
  kind: rig-script
  omega_p: 200.0
  T_S2: -50.0
  duration_s: 17.0
  slip_ref: {r_g: [0.5, 1.0, 2.0], nu: [0.018, 0.008, 0.008]}
  ratio:
    - {t: 1.0, r_g: 2.0, x_p_dot: 0.004}
    - {t: 7.0, r_g: 0.5, x_p_dot: 0.002}
controller: {strategy: integrator}
