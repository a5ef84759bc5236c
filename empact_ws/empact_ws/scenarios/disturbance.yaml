# Load disturbance rejection of the slip controller, thesis §6.4.1 (Figure 6.9): −50 N·m load pulse
# (0.1 s) and step (2 s), and a −100 N·m pulse, at r_g = 0.5, 1 and 2, with ω_p held at 200 rad/s by the
# drive motor's PI (≈ 1 Hz). Base load T_S2 = −50 N·m (assumed: the constant load of the other §6.3–6.4
# simulations; §6.4.1 does not state the base load of Figure 6.9).
# Slip reference: the drive cycles' §7.2 reference (`slip_ref: strategy`: §6.3's 1.8 % at r_g 0.5 and 0.8 %
# at 1 and 2 at high load, rising with the load, lowered at light load so that carrying it needs
# T_ms ≥ 0.1 N·m, ≈ 5 kN), the reference of the rig's disturbance experiments (§6.4.2: it "depends not only
# on the ratio reference, but also on the applied engine torque"); §6.4.1 does not state Figure 6.9's. At
# r_g 0.5 the rig's 17 N·m input puts it at 0.77 %. The bare §6.3 table's 1.8 % needs only 2.7 kN there,
# with μ at 92 % of the traction peak: the −50 N·m pulse then peaks at 6.2 % and −100 N·m at 11.6 %;
# on the §7.2 reference 3.45 % and 8.6 % (the thesis: 2.5 % and 8 %).
# Switching: §6.3's integrator strategy as Figure 6.9 has it (§6.4.1 is the closed loop "including gain
# scheduling and switching strategy" of §6.2–6.3: the integrator held during fast down-shifts only);
# chapter 7's hold at |T_ICE| < 20 N·m is off (T_ice_hold 0). With it, the rig's 17 N·m input holds the
# integrator and the conventional safety floor keeps the slip at 0.32 % under the 0.86 % reference: never
# back within 0.5 % of it after the pulse. Figures: tests/control/test_control_scenarios.py.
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
  slip_ref: strategy   # §7.2 (see above)
  load:
    - {t: 1.0, duration: 0.1, T: -50.0, label: pulse-50}
    - {t: 3.0, duration: 2.0, T: -50.0, label: step-50}
    - {t: 7.0, duration: 0.1, T: -100.0, label: pulse-100}
controller: {strategy: integrator, T_ice_hold: 0.0}   # §6.3 (see above)
cases:
  - {name: r_g-0.5, initial: {r_g: 0.5}}
  - {name: r_g-1.0, initial: {r_g: 1.0}}
  - {name: r_g-2.0, initial: {r_g: 2.0}}
