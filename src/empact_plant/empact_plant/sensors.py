"""Rig sensors, thesis §A.1–A.2: encoders, Hall pick-ups, torque sensors, current monitors.

* Servo encoders, 2048 lines (×4 quadrature): θ = count · 2π / 8192; speed = difference of two
  successive 1 ms samples (the encoder board gives positions only).
* Drive/load motor encoders, 1024 counts per revolution; their speed is the angle difference over
  ``MOTOR_WINDOW`` samples (a 1 ms difference of 1024 counts would resolve only 6 rad/s).
* Hall pick-ups on the primary (24 teeth) and secondary (35 teeth) shafts: each tooth edge is timed
  (the crossing time interpolated within the 1 ms sample, plus Gaussian timing jitter); the speed is
  the angle of the teeth passed divided by their time span over the last ``HALL_WINDOW`` (at least the
  last two edges), as a frequency counter does. The shaft angle is the tooth count (2π/N resolution).
* Torque sensors (T_p between drive motor and TC, T_S1, T_S2) and the driveshaft telemetry T_d:
  the true torque plus Gaussian noise. Servo torques: the applied torque read back through the
  current monitor, T = k (T/k + noise).

All noise comes from one seeded :class:`numpy.random.Generator`, drawn in blocks.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from empact_msgs_py.layouts import check_constants
from empact_plant import layouts as lo
from empact_plant.params import PlantParams

__all__ = ["HALL_WINDOW", "MOTOR_WINDOW", "M_N", "SensorState", "sense"]

HALL_WINDOW = 0.01
"""Time span of teeth used by the Hall speed estimate [s] (assumed frequency-counter gate)."""

MOTOR_WINDOW = 10
"""Samples over which the drive/load motor encoder speed is differenced [-] (assumed, 10 ms)."""

Arr = npt.NDArray[np.float64]
_N_EDGES = 64

# The state, input and auxiliary outputs the sensors read (the kernel's, :mod:`empact_plant.kernel`) and the
# measurement they write (the contract's). Copied here, not imported: numba bakes these constants into this
# file's cached functions and re-reads them only when this file changes.
# --- generated from layouts.STATE by `python -m empact_plant.layouts`: edit the layout, not this block ---
X_THETA_P = 0  # [rad] angle θ_p of the primary pulley and shaft (TC turbine)
X_THETA_MP = 1  # [rad] angle θ_mp of the primary servo M_p
X_THETA_ARP = 2  # [rad] angle θ_arp of the primary ratio-adjustment ring
X_THETA_S = 3  # [rad] angle θ_s of the secondary pulley and shaft
X_THETA_MS = 4  # [rad] angle θ_ms of the secondary servo M_s
X_THETA_ARS = 5  # [rad] angle θ_ars of the secondary ratio-adjustment ring
X_THETA_D = 6  # [rad] angle θ_d of the drive motor S1 or engine (TC impeller)
X_THETA_L = 7  # [rad] angle θ_l of the load motor S2 or dyno roller
X_OMEGA_P = 8  # [rad/s] speed ω_p of the primary pulley and shaft (TC turbine)
X_OMEGA_MP = 9  # [rad/s] speed ω_mp of the primary servo M_p
X_OMEGA_ARP = 10  # [rad/s] speed ω_arp of the primary ratio-adjustment ring
X_OMEGA_S = 11  # [rad/s] speed ω_s of the secondary pulley and shaft
X_OMEGA_MS = 12  # [rad/s] speed ω_ms of the secondary servo M_s
X_OMEGA_ARS = 13  # [rad/s] speed ω_ars of the secondary ratio-adjustment ring
X_OMEGA_D = 14  # [rad/s] speed ω_d of the drive motor S1 or engine (TC impeller)
X_OMEGA_L = 15  # [rad/s] speed ω_l of the load motor S2 or dyno roller
X_X_P = 16  # [m] primary moveable sheave position x_p (eq. 3.9)
X_X_S = 17  # [m] secondary moveable sheave position x_s (eq. 3.9)
X_X_P_DOT = 18  # [m/s] primary sheave speed ẋ_p over the last sub-step
X_X_S_DOT = 19  # [m/s] secondary sheave speed ẋ_s over the last sub-step
X_Z_WORM = 20  # [rad] LuGre bristle deflection z, worm gear (eq. 3.47)
X_Z_SPINDLE_P = 21  # [rad] LuGre bristle deflection z, primary screw and its thrust bearing (eq. 3.41–3.46)
X_Z_SPINDLE_S = 22  # [rad] LuGre bristle deflection z, secondary screw and its thrust bearing (eq. 3.41–3.46)
X_Z_CHAIN = 23  # [rad] LuGre bristle deflection z, chain transmission to the secondary ring
X_Z_SERVO_P = 24  # [rad] LuGre bristle deflection z, primary servo bearings
X_Z_SERVO_S = 25  # [rad] LuGre bristle deflection z, secondary servo bearings
X_TC_LOCKED = 26  # [-] TC lock-up clutch closed (1) or open (0)
X_TC_OFFSET = 27  # [rad] θ_d − θ_p when the lock-up clutch closed
X_T = 28  # [s] simulation time since settle
X_E_MP = 29  # [J] energy into the primary servo
X_E_MS = 30  # [J] energy into the secondary servo
X_E_S1 = 31  # [J] energy from the drive motor S1
X_E_S2 = 32  # [J] energy from the load motor S2
X_E_DISS = 33  # [J] energy dissipated (friction, dampers, belt slip, TC)
X_E_BELT = 34  # [J] axial work into the belt
X_E_LOAD = 35  # [J] energy into the road load
X_Q = 0  # start of theta_p, theta_mp, theta_arp, theta_s, theta_ms, theta_ars, theta_d, theta_l
X_V = 8  # start of omega_p, omega_mp, omega_arp, omega_s, omega_ms, omega_ars, omega_d, omega_l
X_Z = 20  # start of z_worm, z_spindle_p, z_spindle_s, z_chain, z_servo_p, z_servo_s
X_N = 36  # size of STATE
# --- end of the block generated from layouts.STATE ---

# --- generated from layouts.INPUT by `python -m empact_plant.layouts`: edit the layout, not this block ---
U_T_MP = 0  # [N·m] primary servo torque, sanitized and saturated
U_T_MS = 1  # [N·m] secondary servo torque, sanitized and saturated
U_T_S1 = 2  # [N·m] drive motor S1 (engine) torque command, before its speed-dependent limit
U_T_S2 = 3  # [N·m] load motor S2 torque on the driveline, saturated
U_TC_LOCK = 4  # [-] TC lock-up command (1 closes the clutch)
U_N = 5  # size of INPUT
# --- end of the block generated from layouts.INPUT ---

# --- generated from layouts.AUX by `python -m empact_plant.layouts`: edit the layout, not this block ---
AUX_T_W = 0  # [N·m] worm torsion spring torque (Figure 3.8)
AUX_T_C = 1  # [N·m] chain spring torque at the secondary ring (Figure 3.8)
AUX_F_AP = 2  # [N] primary thrust bearing force F_act,p
AUX_F_AS = 3  # [N] secondary thrust bearing force F_act,s
AUX_T_TC = 4  # [N·m] TC input torque (the T_p the torque sensor reads)
AUX_T_D = 5  # [N·m] driveshaft torque T_d
AUX_T_S1 = 6  # [N·m] drive motor torque as delivered (after its speed-dependent limit)
AUX_T_S2 = 7  # [N·m] load motor torque as delivered
AUX_T_RL = 8  # [N·m] road-load torque at the wheels (vehicle)
AUX_KAPPA = 9  # [-] thrust ratio F_p* / F_s (eq. B.1)
AUX_T_F_WORM = 10  # [N·m] LuGre friction torque, worm gear (eq. 3.47)
AUX_T_F_SPINDLE_P = 11  # [N·m] LuGre friction torque, primary screw and its thrust bearing (eq. 3.41–3.46)
AUX_T_F_SPINDLE_S = 12  # [N·m] LuGre friction torque, secondary screw and its thrust bearing (eq. 3.41–3.46)
AUX_T_F_CHAIN = 13  # [N·m] LuGre friction torque, chain transmission to the secondary ring
AUX_T_F_SERVO_P = 14  # [N·m] LuGre friction torque, primary servo bearings
AUX_T_F_SERVO_S = 15  # [N·m] LuGre friction torque, secondary servo bearings
AUX_FRICTION = 10  # start of T_f_worm, T_f_spindle_p, T_f_spindle_s, T_f_chain, T_f_servo_p, T_f_servo_s
AUX_N = 16  # size of AUX
# --- end of the block generated from layouts.AUX ---

# --- generated from layouts.MEASUREMENT by `python -m empact_plant.layouts`: edit the layout, not this block ---
M_THETA_MP = 0  # [rad] Primary servo angle θ_mp (2048-line encoder ×4, eq. 4.1)
M_OMEGA_MP = 1  # [rad/s] Primary servo speed ω_mp (encoder angle differenced over 1 ms)
M_T_MP = 2  # [N·m] Primary servo torque T_mp as applied (current monitor × k_mp, eq. 2.3)
M_THETA_MS = 3  # [rad] Secondary servo angle θ_ms (2048-line encoder ×4, eq. 4.1)
M_OMEGA_MS = 4  # [rad/s] Secondary servo speed ω_ms (encoder angle differenced over 1 ms)
M_T_MS = 5  # [N·m] Secondary servo torque T_ms as applied (current monitor × k_ms, eq. 2.4)
M_THETA_P = 6  # [rad] Primary shaft angle θ_p (Hall pick-up tooth count, 24 teeth)
M_OMEGA_P = 7  # [rad/s] Primary shaft speed ω_p (Hall pick-up, 24 teeth, frequency counter)
M_T_P = 8  # [N·m] Input torque T_p (torque sensor between drive motor and TC, eq. 2.6)
M_THETA_S = 9  # [rad] Secondary shaft angle θ_s (Hall pick-up tooth count, 35 teeth)
M_OMEGA_S = 10  # [rad/s] Secondary shaft speed ω_s (Hall pick-up, 35 teeth, frequency counter)
M_T_D = 11  # [N·m] Driveshaft torque T_d (strain gauges, telemetry, eq. 2.7)
M_THETA_D = 12  # [rad] Drive motor S1 (or engine) angle (1024-count encoder)
M_OMEGA_D = 13  # [rad/s] Drive motor S1 (or engine) speed ω_d (encoder angle over 10 ms)
M_T_S1 = 14  # [N·m] Drive motor S1 (or engine) torque T_S1 as delivered
M_THETA_L = 15  # [rad] Load motor S2 (or dyno roller) angle (1024-count encoder)
M_OMEGA_L = 16  # [rad/s] Load motor S2 (or dyno roller) speed ω_l (encoder angle over 10 ms)
M_T_S2 = 17  # [N·m] Load motor torque T_S2 on the driveline (torque sensor; the dyno brake in the vehicle), positive …
M_N = 18  # size of MEASUREMENT
# --- end of the block generated from layouts.MEASUREMENT ---

for _name, _tag, _layout, _prefix in lo.GENERATED:
    if _name == "sensors.py":
        check_constants(globals(), _layout, _prefix, lo.BLOCKS.get(_layout.name))
del _name, _tag, _layout, _prefix

# Sensor parameter vector.
(SP_ENC, SP_HP, SP_HS, SP_JIT, SP_TN, SP_DN, SP_IN, SP_MENC, SP_KP, SP_KS, SP_WIN) = range(11)
SP_N = 11


class SensorState:
    """Per-run sensor memory: previous quantized angles, Hall edge rings and the noise buffer."""

    def __init__(self, p: PlantParams, rng: np.random.Generator) -> None:
        s = p.sensors
        self.rng = rng
        self.sp = np.array([s.encoder_lines, s.hall_teeth_p, s.hall_teeth_s, s.hall_jitter, s.torque_noise,
                            s.driveshaft_noise, s.current_noise, s.motor_encoder_lines, p.servo_p.k,
                            p.servo_s.k, HALL_WINDOW])
        self.prev = np.zeros(6)  # previous true angles: mp, ms, d, l, p, s
        self.prev_q = np.zeros(4)  # previous quantized servo/motor angles
        self.motor_hist = np.zeros((2, MOTOR_WINDOW + 1))  # quantized motor angles, oldest first (ring)
        self.motor_head = np.zeros(1)
        self.edge_t = np.zeros((2, _N_EDGES))
        self.edge_n = np.zeros((2, _N_EDGES))
        self.hall = np.zeros((2, 3))  # last tooth count, number of stored edges, ring head
        self.noise = rng.standard_normal(8192)
        self.k = 0

    def reset(self, angles: Arr, speeds: Arr, t: float) -> None:
        """Start from true angles [θ_mp, θ_ms, θ_d, θ_l, θ_p, θ_s] and speeds at time t (steady history)."""
        self.prev[:6] = angles
        lines = np.array([4.0 * self.sp[SP_ENC], 4.0 * self.sp[SP_ENC], self.sp[SP_MENC], self.sp[SP_MENC]])
        for i in range(4):
            # Quantized angle one sample ago, so that the first speed reading is the steady one.
            earlier = angles[i] - speeds[i] * 1e-3
            self.prev_q[i] = math.floor(earlier * lines[i] / (2 * math.pi)) * 2 * math.pi / lines[i]
        for j in range(2):
            for m in range(MOTOR_WINDOW + 1):
                past = angles[2 + j] - speeds[2 + j] * 1e-3 * (MOTOR_WINDOW + 1 - m)
                c = lines[2 + j] / (2 * math.pi)
                self.motor_hist[j, m] = math.floor(past * c) / c
        self.motor_head[0] = 0.0
        for j, (teeth, ang, w) in enumerate(((self.sp[SP_HP], angles[4], speeds[4]),
                                             (self.sp[SP_HS], angles[5], speeds[5]))):
            n_now = math.floor(ang * teeth / (2 * math.pi))
            self.hall[j] = (n_now, 0, 0)
            if abs(w) > 1e-6:
                # Synthesize the edges of the last window at constant speed.
                pitch = 2 * math.pi / teeth
                count = min(_N_EDGES - 1, max(2, int(abs(w) * HALL_WINDOW / pitch) + 2))
                for m in range(count - 1, -1, -1):
                    n = n_now - m if w > 0 else n_now + 1 + m
                    te = t - (ang - n * pitch) / w
                    head = int(self.hall[j, 2])
                    self.edge_t[j, head] = te
                    self.edge_n[j, head] = n
                    self.hall[j, 2] = (head + 1) % _N_EDGES
                    self.hall[j, 1] = min(self.hall[j, 1] + 1, _N_EDGES)

    def draw(self) -> Arr:
        """The noise buffer, refilled when nearly used up (returns the buffer; index in ``self.k``)."""
        if self.k > self.noise.size - 32:
            self.noise = self.rng.standard_normal(8192)
            self.k = 0
        return self.noise


@njit(cache=True)
def _hall(teeth: float, ang: float, ang_prev: float, t: float, dt: float, jitter: float, noise: Arr, k: int,
          row: int, hall: Arr, edge_t: Arr, edge_n: Arr, window: float) -> tuple[float, float, int]:
    pitch = 2.0 * math.pi / teeth
    n_now = math.floor(ang / pitch)
    n_last = hall[row, 0]
    step = 1.0 if n_now > n_last else -1.0
    n = n_last
    while n != n_now:
        edge = n + 1.0 if step > 0 else n
        theta_edge = edge * pitch
        frac = (theta_edge - ang_prev) / (ang - ang_prev) if ang != ang_prev else 1.0
        frac = min(max(frac, 0.0), 1.0)
        te = t - dt + frac * dt + jitter * noise[k]
        k += 1
        if k >= noise.size:
            k = 0
        head = int(hall[row, 2])
        edge_t[row, head] = te
        edge_n[row, head] = n + step  # tooth count after the edge
        hall[row, 2] = (head + 1) % edge_t.shape[1]
        hall[row, 1] = min(hall[row, 1] + 1, edge_t.shape[1])
        n += step
    hall[row, 0] = n_now
    count = int(hall[row, 1])
    theta_meas = n_now * pitch
    if count < 2:
        return theta_meas, 0.0, k
    size = edge_t.shape[1]
    last = (int(hall[row, 2]) - 1) % size
    t_last = edge_t[row, last]
    n_last_edge = edge_n[row, last]
    first = last
    used = 1
    while used < count:
        cand = (first - 1) % size
        if t_last - edge_t[row, cand] > window and used >= 2:
            break
        first = cand
        used += 1
    span = t_last - edge_t[row, first]
    if span <= 0.0:
        return theta_meas, 0.0, k
    w = (n_last_edge - edge_n[row, first]) * pitch / span
    # No edge for longer than the last period: the speed can only be lower (frequency counter timeout).
    since = t - t_last
    if since > abs(span / max(used - 1, 1)) and w != 0.0:
        w = math.copysign(min(abs(w), pitch / since), w)
    return theta_meas, w, k


@njit(cache=True)
def sense(sp: Arr, X: Arr, U: Arr, aux: Arr, t: float, dt: float, prev: Arr, prev_q: Arr, motor_hist: Arr,
          motor_head: Arr, hall: Arr, edge_t: Arr, edge_n: Arr, noise: Arr, k: int, out: Arr) -> int:
    """Write the measurement (layout ``MEASUREMENT``) into ``out`` from the true state X, the applied input U
    and the kernel's auxiliary outputs aux; return the noise index."""
    lines = (4.0 * sp[SP_ENC], 4.0 * sp[SP_ENC], sp[SP_MENC], sp[SP_MENC])
    angles = (X[X_THETA_MP], X[X_THETA_MS], X[X_THETA_D], X[X_THETA_L])  # the encoders' shafts
    qa = np.empty(4)
    qw = np.empty(4)
    for i in range(4):
        c = lines[i] / (2.0 * math.pi)
        qa[i] = math.floor(angles[i] * c) / c
        qw[i] = (qa[i] - prev_q[i]) / dt
        prev_q[i] = qa[i]
    # Motor speeds over the window: the ring slot at ``head`` holds the angle MOTOR_WINDOW + 1 samples ago.
    n_hist = motor_hist.shape[1]
    head = int(motor_head[0])
    for j in range(2):
        oldest = motor_hist[j, (head + 1) % n_hist]
        motor_hist[j, head] = qa[2 + j]
        qw[2 + j] = (qa[2 + j] - oldest) / (dt * (n_hist - 1))
    motor_head[0] = (head + 1) % n_hist
    th_p, w_p, k = _hall(sp[SP_HP], X[X_THETA_P], prev[4], t, dt, sp[SP_JIT], noise, k, 0, hall, edge_t, edge_n,
                         sp[SP_WIN])
    th_s, w_s, k = _hall(sp[SP_HS], X[X_THETA_S], prev[5], t, dt, sp[SP_JIT], noise, k, 1, hall, edge_t, edge_n,
                         sp[SP_WIN])
    for i in range(4):
        prev[i] = angles[i]
    prev[4] = X[X_THETA_P]
    prev[5] = X[X_THETA_S]
    out[M_T_MP] = sp[SP_KP] * (U[U_T_MP] / sp[SP_KP] + sp[SP_IN] * noise[k])
    out[M_T_MS] = sp[SP_KS] * (U[U_T_MS] / sp[SP_KS] + sp[SP_IN] * noise[k + 1])
    out[M_T_P] = aux[AUX_T_TC] + sp[SP_TN] * noise[k + 2]
    out[M_T_D] = aux[AUX_T_D] + sp[SP_DN] * noise[k + 3]
    out[M_T_S1] = aux[AUX_T_S1] + sp[SP_TN] * noise[k + 4]
    out[M_T_S2] = aux[AUX_T_S2] + sp[SP_TN] * noise[k + 5]
    k += 6
    out[M_THETA_MP] = qa[0]
    out[M_OMEGA_MP] = qw[0]
    out[M_THETA_MS] = qa[1]
    out[M_OMEGA_MS] = qw[1]
    out[M_THETA_P] = th_p
    out[M_OMEGA_P] = w_p
    out[M_THETA_S] = th_s
    out[M_OMEGA_S] = w_s
    out[M_THETA_D] = qa[2]
    out[M_OMEGA_D] = qw[2]
    out[M_THETA_L] = qa[3]
    out[M_OMEGA_L] = qw[3]
    return k
