# FTP72 (EPA UDDS) on the test rig with prototype P2, thesis §7.3 (Figure 7.4): the driver follows the
# cycle speed with a PI (~1 Hz) and an idle guard (764 rpm), the load motor emulates the 1360 kg vehicle
# (road load + inertia, empact_strategy.vehicle.RoadLoad), the strategy runs the E-line variogram, the
# 4/6/10 mm/s pulley-speed limits with the 5 Hz Butterworth, the slip reference of §7.2 and the TC
# lock-up strategy (open below 1300 rpm). Summary: empact_strategy.summary.summarize; figure: .plot.
name: ftp72
description: "FTP72 drive cycle on the rig (P2), strategy + driver of §7.1-7.3, 1369 s"
config: rig-p2-3rd
duration_s: null          # until the source is done (1369 s, the end of the trace)
seed: 0
# LOW with an open TC and the engine at idle (omega_p = omega_d = 80 rad/s = 764 rpm: Plant.settle
# puts the drive motor at omega_p). The secondary then turns at 32 rad/s (~6 km/h); the driver's
# standstill brake stops it within the first second.
initial: {r_g: 0.4, omega_p: 80.0, T_ms: 0.2, T_load: 0.0, tc_locked: false}
source:
  kind: drive-cycle
  cycle: ftp72
  rate_hz: 100.0
controller: {}
