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

from empact_plant.params import PlantParams

__all__ = ["HALL_WINDOW", "MOTOR_WINDOW", "SensorState", "sense"]

HALL_WINDOW = 0.01
"""Time span of teeth used by the Hall speed estimate [s] (assumed frequency-counter gate)."""

MOTOR_WINDOW = 10
"""Samples over which the drive/load motor encoder speed is differenced [-] (assumed, 10 ms)."""

Arr = npt.NDArray[np.float64]
_N_EDGES = 64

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
def sense(sp: Arr, truth: Arr, t: float, dt: float, prev: Arr, prev_q: Arr, motor_hist: Arr, motor_head: Arr,
          hall: Arr, edge_t: Arr, edge_n: Arr, noise: Arr, k: int, out: Arr) -> int:
    """Measurement vector (Measurement field order) from the true signals; returns the noise index.

    truth: [θ_mp, θ_ms, θ_d, θ_l, θ_p, θ_s, T_mp, T_ms, T_p, T_d, T_S1, T_S2].
    """
    lines = (4.0 * sp[SP_ENC], 4.0 * sp[SP_ENC], sp[SP_MENC], sp[SP_MENC])
    qa = np.empty(4)
    qw = np.empty(4)
    for i in range(4):
        c = lines[i] / (2.0 * math.pi)
        qa[i] = math.floor(truth[i] * c) / c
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
    th_p, w_p, k = _hall(sp[SP_HP], truth[4], prev[4], t, dt, sp[SP_JIT], noise, k, 0, hall, edge_t, edge_n,
                         sp[SP_WIN])
    th_s, w_s, k = _hall(sp[SP_HS], truth[5], prev[5], t, dt, sp[SP_JIT], noise, k, 1, hall, edge_t, edge_n,
                         sp[SP_WIN])
    for i in range(6):
        prev[i] = truth[i]
    T_mp = sp[SP_KP] * (truth[6] / sp[SP_KP] + sp[SP_IN] * noise[k])
    T_ms = sp[SP_KS] * (truth[7] / sp[SP_KS] + sp[SP_IN] * noise[k + 1])
    T_p = truth[8] + sp[SP_TN] * noise[k + 2]
    T_d = truth[9] + sp[SP_DN] * noise[k + 3]
    T_S1 = truth[10] + sp[SP_TN] * noise[k + 4]
    T_S2 = truth[11] + sp[SP_TN] * noise[k + 5]
    k += 6
    out[0] = qa[0]
    out[1] = qw[0]
    out[2] = T_mp
    out[3] = qa[1]
    out[4] = qw[1]
    out[5] = T_ms
    out[6] = th_p
    out[7] = w_p
    out[8] = T_p
    out[9] = th_s
    out[10] = w_s
    out[11] = T_d
    out[12] = qa[2]
    out[13] = qw[2]
    out[14] = T_S1
    out[15] = qa[3]
    out[16] = qw[3]
    out[17] = T_S2
    return k
