# Empact prototype P2 on the TU/e test rig (thesis §3.1, §A.1–A.2): the FTP72 set of chapter 7.
# Every leaf: value, unit, source (thesis / derived / assumed — with where or why).

geometry:
  beta: {value: 0.19198621771937624, unit: rad, source: "assumed: 11 deg half wedge angle, the standard VDT pushbelt pulley (the CK2 variator is kept, §2)"}
  a: {value: 0.155, unit: m, source: "assumed: CK2 centre distance for 2-litre engines (Jatco CK2 [1]); gives 0.5->2.0 in 6.5 s at 2 mm/s against ~7 s in §3.5"}
  L0: {value: 0.632, unit: m, source: "assumed: VDT 24/9 pushbelt length for the CK2; R_0 = 51 mm, R_min = 28 mm at LOW 0.4"}
  r_g_min: {value: 0.4, unit: "-", source: "thesis: LOW = 0.4 (Figure 3.6)"}
  r_g_max: {value: 2.26, unit: "-", source: "thesis: OD = 2.26 (Figure 3.6)"}

actuation:
  z: {value: 2.0, unit: "-", source: "assumed: annulus/sun ratio of the four equal epicyclic sets; only the products s*z/r_w and r_r*r_c/(s*z) are observable"}
  s: {value: 4.7746482927568605e-4, unit: m/rad, source: "assumed: 3 mm/rev spindle lead (3e-3 / 2 pi)"}
  r_w: {value: 19.098593171027442, unit: "-", source: "derived: s*z/r_w = 5e-5 m/rad so that 1 rad of theta_mp = 0.05 mm of sheave travel (§6.4.1)"}
  r_c: {value: 2.0, unit: "-", source: "assumed: chain reduction; only r_r*r_c is observable"}
  r_r: {value: 23.873241463784303, unit: "-", source: "derived: r_r*r_c/(s*z) = 5e4 1/m so that T_ms = 0.2 N m gives F_s = 10 kN friction-free (§3.5)"}

servo_p:
  k: {value: 0.16931, unit: N m/A, source: "derived: from the stated voltage constant 17.73 V/krpm (k = K_e*60/(2 pi 1000)); Table A.1's 3.757 N m/A equals its continuous torque and contradicts K_e"}
  R: {value: 0.65, unit: ohm, source: "thesis: Table A.1, P2 primary"}
  J: {value: 7.1e-5, unit: kg m^2, source: "thesis: Table A.1, P2 primary"}
  T_max: {value: 13.2, unit: N m, source: "thesis: Table A.1, P2 primary"}
  T_cont: {value: 3.757, unit: N m, source: "thesis: Table A.1, P2 primary"}
  amp_loss: {value: 25.0, unit: W, source: "thesis: amplifier dissipation 25 W (§2.2.1)"}

servo_s:
  k: {value: 0.114, unit: N m/A, source: "thesis: Table A.1, P2 secondary (consistent with 8.85 V/krpm = 0.0845 N m/A within the usual torque/voltage constant spread)"}
  R: {value: 0.659, unit: ohm, source: "thesis: Table A.1, P2 secondary"}
  J: {value: 3.68e-5, unit: kg m^2, source: "thesis: Table A.1, P2 secondary"}
  T_max: {value: 0.829, unit: N m, source: "thesis: Table A.1, P2 secondary"}
  T_cont: {value: 0.515, unit: N m, source: "thesis: Table A.1, P2 secondary"}
  amp_loss: {value: 25.0, unit: W, source: "thesis: amplifier dissipation 25 W (§2.2.1)"}

belt:
  EA: {value: 7.0e+6, unit: N, source: "assumed: VDT 24/9-type pushbelt, 2 packs x 9 maraging-steel bands of 0.185 mm x 10.5 mm (A = 35 mm^2), E = 200 GPa"}
  mu1: {value: 0.08, unit: "-", source: "assumed: lubricated steel band-block (saddle) friction, the order used by Kobayashi [54] and Vroemen [111]"}
  mu2: {value: 0.09, unit: "-", source: "assumed: lubricated block-sheave friction; of the order of the peak traction coefficient of Figure 3.6a"}
  rho_b: {value: 0.28, unit: kg/m, source: "assumed: band mass per length, 35 mm^2 of steel at 7900 kg/m^3 (F_B = rho_b v^2)"}
  rho_c: {value: 1.0, unit: kg/m, source: "assumed: block mass per length, ~1.8 g per 1.8 mm thick block of a 24 mm belt (F_C = rho_c v^2)"}
  dR: {value: 1.0e-3, unit: m, source: "assumed: band saddle to rocking-edge distance Delta R of a 24 mm block (eq. 3.19)"}
  b_s_close: {value: 2.0e+6, unit: N s/m, source: "thesis: Shafai damping for xdot_p > 0, §3.2.4 (eq. 3.26, Figure 3.7a)"}
  b_s_open: {value: 1.5e+6, unit: N s/m, source: "thesis: Shafai damping for xdot_p < 0, §3.2.4 (eq. 3.26, Figure 3.7a)"}

traction:
  r_g_nodes: {value: [0.4, 1.1, 2.26], unit: "-", source: "thesis: LOW, MED and OD curves of Figure 3.6"}
  mu_max: {value: [0.095, 0.088, 0.078], unit: "-", source: "assumed: peak traction near 0.09-0.1 as in belt-box measurements [11]; OD value derived so that F_s = 30 kN carries T_p = 260 N m in OD with min(F_p, F_s) (App. B.1)"}
  nu_peak: {value: [0.026, 0.011, 0.010], unit: "-", source: "derived: together with traction.c_F, fitted so that the efficiency optimum is at nu = 1.8 % (r_g 0.5) and 0.8 % (r_g 1 and 2), the slip references of §6.3/§6.4.1"}
  shape: {value: [1.5, 1.5, 1.5], unit: "-", source: "assumed: mild decrease after the peak (tail 0.71 mu_max), Figure 3.6a and the small negative c_br at nu = 4 % in Figure B.2"}
  c_F: {value: 3.0e-4, unit: m, source: "assumed: bearing and band/block loss torque per newton of clamping force (3 N m per shaft at 10 kN), giving ~92-95 % variator efficiency at the optimum (Figure 2.8, 3.6b)"}
  T_0: {value: 0.3, unit: N m, source: "assumed: load-independent seal and bearing drag per variator shaft"}
  c_w: {value: 1.0e-3, unit: N m s/rad, source: "assumed: oil churning drag per variator shaft (0.15 N m at 150 rad/s)"}
  v_reg: {value: 0.5, unit: m/s, source: "assumed: slip is referred to max(|v_p|, 0.5 m/s) so that it stays finite at standstill (App. B.2); 0.5 m/s is omega_p ~ 10-18 rad/s, far below the rig's operating speeds"}
