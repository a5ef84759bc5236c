# Rig shifting experiments, thesis §6.4.2 (Figures 6.15–6.16): ratio changes at −4, +4, −6 mm/s
# (Figure 6.16, the −6 mm/s one an emergency stop) and LOW ↔ OD at ±2 mm/s (Figure 6.15);
# ω_p,ref = 150 rad/s, T_S2 = −20 N·m. Slip reference as in §6.3 (the rig's torque-dependent table of
# chapter 7 is the strategy's; assumed: the §6.3 ratio table).
name: shift-rig
description: "shifts at −4, +4, −6, +2, −2 mm/s, ω_p 150 rad/s, T_S2 −20 N·m (§6.4.2)"
config: rig-p2
duration_s: 31.0
seed: 0
initial: {r_g: 2.0, omega_p: 150.0, T_ms: auto, T_load: -20.0, tc_locked: true}
source:
  kind: rig-script
  omega_p: 150.0
  T_S2: -20.0
  duration_s: 31.0
  slip_ref: {r_g: [0.5, 1.0, 2.0], nu: [0.018, 0.008, 0.008]}
  ratio:
    - {t: 1.0, r_g: 0.5, x_p_dot: 0.004}
    - {t: 6.0, r_g: 2.0, x_p_dot: 0.004}
    - {t: 11.0, r_g: 0.5, x_p_dot: 0.006}
    - {t: 15.0, r_g: 2.0, x_p_dot: 0.002}
    - {t: 23.0, r_g: 0.5, x_p_dot: 0.002}
controller: {strategy: integrator}
