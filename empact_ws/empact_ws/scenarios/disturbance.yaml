# Load disturbance rejection of the slip controller, thesis §6.4.1 (Figure 6.9): −50 N·m load pulse
# (0.1 s) and step (2 s), and a −100 N·m pulse, at r_g = 0.5, 1 and 2, with ω_p held at 200 rad/s by the
# drive motor's PI (≈ 1 Hz). Base load T_S2 = −50 N·m (assumed: the constant load of the other §6.3–6.4
# simulations; §6.4.1 does not state the base load of Figure 6.9).
name: disturbance
description: "−50 N·m load pulse 0.1 s and step 2 s, −100 N·m pulse, at r_g 0.5 / 1 / 2 (§6.4.1)"
config: rig-p2
duration_s: 10.0
seed: 0
initial: {r_g: 1.0, omega_p: 200.0, T_ms: auto, T_load: -50.0, tc_locked: true}
source:
  kind: rig-script
  omega_p: 200.0
  T_S2: -50.0
  duration_s: 10.0
  slip_ref: {r_g: [0.5, 1.0, 2.0], nu: [0.018, 0.008, 0.008]}   # §6.3 / §6.4.1
  load:
    - {t: 1.0, duration: 0.1, T: -50.0, label: pulse-50}
    - {t: 3.0, duration: 2.0, T: -50.0, label: step-50}
    - {t: 7.0, duration: 0.1, T: -100.0, label: pulse-100}
controller: {strategy: integrator}
cases:
  - {name: r_g-0.5, initial: {r_g: 0.5}}
  - {name: r_g-1.0, initial: {r_g: 1.0}}
  - {name: r_g-2.0, initial: {r_g: 2.0}}
