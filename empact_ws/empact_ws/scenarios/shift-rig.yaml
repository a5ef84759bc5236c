# Rig shifting experiments, thesis §6.4.2 (Figures 6.15–6.16): ratio changes at −4, +4, −6 mm/s
# (Figure 6.16, the −6 mm/s one an emergency stop) and LOW ↔ OD at ±2 mm/s (Figure 6.15);
# ω_p,ref = 150 rad/s, T_S2 = −20 N·m. Slip reference: "chosen ratio and input torque dependent, as described
# in the previous section and further outlined in Chapter 7" (§6.4.2), i.e. the drive cycles' §7.2 reference
# (`slip_ref: strategy`); switching: chapter 7's (the controller default, integrator held below
# |T_ICE| 20 N·m and for ẋ_p,ref < −2 mm/s), which §6.4.2 describes for these runs. On §6.3's fixed table
# instead (1.8 / 0.8 / 0.8 %): max |e_θmp| 0.80 rad, slip peak 1.2 %, servo peak 310 W (the higher slip
# needs less clamping).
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
  slip_ref: strategy   # §7.2 (see above)
  ratio:
    - {t: 1.0, r_g: 0.5, x_p_dot: 0.004}
    - {t: 6.0, r_g: 2.0, x_p_dot: 0.004}
    - {t: 11.0, r_g: 0.5, x_p_dot: 0.006}
    - {t: 15.0, r_g: 2.0, x_p_dot: 0.002}
    - {t: 23.0, r_g: 0.5, x_p_dot: 0.002}
controller: {strategy: integrator}
