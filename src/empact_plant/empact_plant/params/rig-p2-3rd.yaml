# Prototype P2 on the rig with the fixed gearbox in 3rd gear: the FTP72 set of §7.3.
# §A.2: "Depending on the speed and torque requirements of the experiment, the transmission is used in 3rd
# gear (r_GB = 5.36) or in 5th gear (r_GB = 3.15)". The urban cycle needs wheel torque more than speed: in
# 5th gear the 267 N·m load motor cannot hold the emulated vehicle against the open converter's drag at
# idle (≈ 850 N·m at the wheels in LOW), so the vehicle creeps; in 3rd gear it can (91 km/h, the cycle's
# top speed, is 4160 rpm at the load motor, below its 5000 rpm). Everything else is rig-p2.
base: rig-p2
driveline:
  r_GB: {value: 5.36, unit: "-", source: "thesis: §A.2, Nissan Primera gearbox in 3rd gear (chosen for the FTP72 torque requirement)"}
