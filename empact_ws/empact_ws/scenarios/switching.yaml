# K3 switching strategies, thesis §6.3 (Figure 6.8): OD → LOW at ẋ_p,ref = −4 mm/s, T_S2 = −50 N·m,
# ω_p = 200 rad/s; slip reference 0.8 % at r_g 2 and 1, 1.8 % at 0.5. The four strategies: no switching,
# K3 off for T_p < 20 N·m, off for T_p < 30 N·m, integrator switching.
name: switching
description: "the four K3 switching strategies of §6.3, OD → LOW at −4 mm/s, T_S2 −50 N·m"
config: rig-p2
duration_s: 7.0
seed: 0
initial: {r_g: 2.0, omega_p: 200.0, T_ms: auto, T_load: -50.0, tc_locked: true}
source:
  kind: rig-script
  omega_p: 200.0
  T_S2: -50.0
  duration_s: 7.0
  slip_ref: {r_g: [0.5, 1.0, 2.0], nu: [0.018, 0.008, 0.008]}
  ratio:
    - {t: 1.0, r_g: 0.5, x_p_dot: 0.004}
cases:
  - {name: none, controller: {strategy: none}}
  - {name: off-tp20, controller: {strategy: off-tp20}}
  - {name: off-tp30, controller: {strategy: off-tp30}}
  - {name: integrator, controller: {strategy: integrator}}
