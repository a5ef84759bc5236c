# The Audi A3 2.0 FSI with the Empact CVT on the chassis dyno, thesis §7.4 (Figure 7.7): a scripted
# pedal cycle (launch, 55 % to 70 km/h, soft braking to 12 km/h, 50 % to 80 km/h, five short kickdowns
# at 60 %, relatively fast braking to standstill; TC closed 239-521 s; script timing in
# empact_strategy.cycles) with the overdrive limited to r_g = 1.95 by software (§7.4). The plant's
# vehicle section carries the 1360 kg road load; the source commands the brakes on the load side.
name: audi-a3
description: "Audi A3 chassis-dyno pedal cycle with kickdowns and a hard stop, OD limited to 1.95 (§7.4), 540 s"
config: audi-a3
duration_s: null          # until the source is done (540 s, the end of the script)
seed: 0
initial: {r_g: 0.4, omega_p: 80.0, T_ms: 0.2, T_load: 0.0, tc_locked: false}
source:
  kind: drive-cycle
  cycle: audi-a3
  od_limit: 1.95
  rate_hz: 100.0
controller: {}
