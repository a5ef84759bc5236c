# Load disturbance rejection of the slip controller, thesis §6.4.1 (Figure 6.9): −50 N·m load pulse
# (0.1 s) and step (2 s), and a −100 N·m pulse, at r_g = 0.5, 1 and 2, with ω_p held at 200 rad/s by the
# drive motor's PI (≈ 1 Hz). Base load T_S2 = −50 N·m (assumed: the constant load of the other §6.3–6.4
# simulations; §6.4.1 does not state the base load of Figure 6.9).
# A hybrid: Figure 6.9's load script with the slip reference and switching of §6.4.2's rig disturbance
# experiments (Figures 6.13-6.14, whose own results were peaks of 3-5 %, back within 0.2 s).
# Slip reference (assumed: §6.4.1 does not state Figure 6.9's): the drive cycles' §7.2 one (`slip_ref:
# strategy`: §6.3's 1.8 % at r_g 0.5 and 0.8 % at 1 and 2 at high load, lower at lower load with assumed
# fractions, and lowered at light load so that carrying it needs T_ms ≥ 0.1 N·m friction-free, ≈ 5 kN). It
# follows the drive torque, so it rises during a load (at r_g 0.5 0.99 % over the pulse, 0.82 % before).
# The controller is the default one, with chapter 7's switching (K3's integrator held below |T_ICE|
# 20 N·m). At r_g 0.5 the rig's 17 N·m holds it and the project's conventional safety floor (safe_margin,
# not in the thesis) sets the clamping: the slip is not regulated but sits at 0.45 %, 0.37 % under its
# 0.82 % reference, inside the row's 0.5 % band; the pulse lifts |T_ICE| past 20 N·m for 0.27 s, and K3
# integrates through most of the recovery. With a 50 N·m margin the slip sits 0.55 % under: out of the band.
# §6.3's simulations, and Figure 6.10's, had a fixed 1.8 / 0.8 / 0.8 % table instead. On it r_g 0.5 misses
# the row: with the hold the floor keeps the slip at 0.46 %, far under 1.8 %; without it (T_ice_hold 0) the
# 17 N·m needs only T_ms 0.05 N·m (2.7 kN), half the minimum §7.2 sets because actuation friction makes so
# light a clamping hard to control, and the −50 N·m pulse peaks at 6.2 % (−100 N·m 11.6 %). r_g 1 and 2 meet
# it on the table too (3.1 / 2.1 %). Figures: tests/control/test_control_scenarios.py.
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
  slip_ref: strategy   # §7.2, assumed (see above)
  load:
    - {t: 1.0, duration: 0.1, T: -50.0, label: pulse-50}
    - {t: 3.0, duration: 2.0, T: -50.0, label: step-50}
    - {t: 7.0, duration: 0.1, T: -100.0, label: pulse-100}
controller: {strategy: integrator}
cases:
  - {name: r_g-0.5, initial: {r_g: 0.5}}
  - {name: r_g-1.0, initial: {r_g: 1.0}}
  - {name: r_g-2.0, initial: {r_g: 2.0}}
