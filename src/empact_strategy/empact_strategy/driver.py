"""The driver of §7.3: PI on the speed error, idle-speed guard, torque split, road-load feedforward.

Per sample (100 Hz by default), with v_ref and a_ref from the cycle and v, ω_e measured:

1. wheel force demand F = m a_ref + F_road(v_ref) + K_p e_v + K_i ∫e_v (feedforward of the vehicle
   inertia, rolling resistance and air drag plus a PI on e_v = v_ref − v with a closed-loop bandwidth of
   ≈ 1 Hz on the vehicle mass, :func:`pi_gains`); the PI correction is limited to ±m·2 m/s²;
   conditional integration (anti-windup) while the engine is at full load or the correction is at its
   limit, and the integrator cleared while the vehicle is held at standstill;
2. the engine torque demand T_e = F r_wheel r_g i_FDR; if it is below the closed-throttle torque
   T_0(ω_e) (or the TC is open) the engine stays at T_0 and the rest becomes brake torque at the wheels;
   at standstill with v_ref = 0 the driver holds the brake (no creep, [22]);
3. idle guard: T_e = max(T_e, K_idle (ω_idle − ω_e)), a P-feedback on the engine speed around
   764 rpm — "the maximum of these controller output torques is the required engine torque" (§7.3);
   the engine delivers it with a first-order torque response (τ = 50 ms, assumed);
4. the throttle is back-computed from the torque map, φ = φ(T_e, ω_e) (Figure 7.1(b)).

In the pedal-script mode (§7.4) the script sets throttle and brake directly (T_e = T_e(φ, ω_e), with
the same idle guard acting as the engine's idle control), or asks the PI to hold a speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from empact_strategy.engine import RPM, EngineModel
from empact_strategy.errors import ParameterError
from empact_strategy.vehicle import Driveline, RoadLoad

__all__ = ["Driver", "DriverOutput", "DriverParams", "pi_gains"]


def pi_gains(mass: float, f_bw: float, zeta: float = 1.0) -> tuple[float, float]:
    """PI gains (K_p [N/(m/s)], K_i [N/m]) for a closed-loop −3 dB bandwidth f_bw [Hz] on a mass [kg].

    Loop m v̇ = K_p e + K_i ∫e: closed loop (2ζω_n s + ω_n²) / (s² + 2ζω_n s + ω_n²) with
    K_p = 2ζω_n m, K_i = ω_n² m. Its −3 dB frequency is x ω_n with x² = 1 + 2ζ² + √((1 + 2ζ²)² + 1)
    (from |T(jxω_n)|² = ½), so ω_n = 2π f_bw / x.
    """
    if mass <= 0.0 or f_bw <= 0.0 or zeta <= 0.0:
        raise ParameterError("driver.pi", (mass, f_bw, zeta), "mass, bandwidth and damping must be > 0")
    a = 1.0 + 2.0 * zeta**2
    x = math.sqrt(a + math.sqrt(a * a + 1.0))
    w_n = 2.0 * math.pi * f_bw / x
    return 2.0 * zeta * w_n * mass, w_n**2 * mass


@dataclass(frozen=True, slots=True)
class DriverParams:
    """Driver tuning (§7.3)."""

    f_bw: float = 1.0
    """Closed-loop bandwidth of the speed loop [Hz] — thesis §7.3 (≈ 1 Hz)."""
    zeta: float = 1.0
    """Damping of the speed loop's closed-loop poles [-] — assumed (no overshoot)."""
    n_idle_rpm: float = 764.0
    """Engine idle speed [rpm] — thesis §7.3."""
    K_idle: float = 20.0
    """Idle-guard gain [N·m per rad/s] — assumed: ≈ 2 N·m per rpm, so the ≈ 37 N·m drag of rig P2's open
    TC at idle costs < 20 rpm of droop; K Δt / J_d = 0.8 on the 0.25 kg·m² drive side at 100 Hz."""
    tau_engine: float = 0.05
    """Time constant of the engine's torque response to a new torque request [s] — assumed: intake
    manifold filling of a 2 L SI engine (≈ 3 Hz). The drive motor emulates the engine, so its command
    carries this lag."""
    v_stop: float = 0.5
    """Below this speed with v_ref = 0 the driver holds the brake [m/s] — assumed."""
    brake_hold: float = 1500.0
    """Holding brake torque at the wheels at standstill [N·m] — assumed: well above the creep torque of
    an open TC at idle (≈ 600 N·m at the wheels in LOW on rig P2)."""
    a_correction_max: float = 2.0
    """Largest acceleration the PI correction may ask for, |K_p e + I| ≤ m·a [m/s²] — assumed: a driver
    corrects a speed error gently (the cycle's own acceleration comes from the feedforward)."""
    T_brake_max: float = 4000.0
    """Wheel brake torque at full pedal [N·m] — assumed: ≈ 1 g on 1360 kg at 0.30 m (pedal-script mode)."""

    def __post_init__(self) -> None:
        for name in ("f_bw", "zeta", "n_idle_rpm", "K_idle", "v_stop", "T_brake_max", "a_correction_max",
                     "tau_engine"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(f"driver.{name}", getattr(self, name), "must be > 0")
        if self.brake_hold < 0.0:
            raise ParameterError("driver.brake_hold", self.brake_hold, "must be >= 0")


@dataclass(frozen=True, slots=True)
class DriverOutput:
    """The driver's answer for one sample."""

    T_e: float
    """Engine torque T_e [N·m] (the drive motor S1 command on the rig)."""
    T_brake: float
    """Brake torque at the wheels, ≥ 0 [N·m] (a magnitude: it opposes motion)."""
    throttle: float
    """Throttle φ ∈ [0, 1] (back-computed from the torque map, or the script's pedal)."""
    T_e_demand: float
    """Engine torque demand of the speed controller before the split and the idle guard [N·m]."""
    brake_decel: float
    """Braking deceleration the driver asks for, T_brake / (m r_wheel) [m/s²] (emergency detection)."""


class Driver:
    """Speed-following driver of §7.3 (see the module docstring)."""

    def __init__(self, engine: EngineModel, road: RoadLoad, driveline: Driveline,
                 params: DriverParams | None = None) -> None:
        self.engine = engine
        self.road = road
        self.driveline = driveline
        self.params = params if params is not None else DriverParams()
        self.K_p, self.K_i = pi_gains(road.mass, self.params.f_bw, self.params.zeta)
        self.omega_idle = self.params.n_idle_rpm * RPM
        self.reset()

    def reset(self) -> None:
        """Integrator to zero, engine torque response at rest."""
        self.integral = 0.0
        self._T_e: float | None = None

    def _engine_response(self, dt: float, T_e: float) -> float:
        """First-order engine torque response (exact discretization) to the request T_e."""
        if self._T_e is None:
            self._T_e = T_e
        else:
            self._T_e += (T_e - self._T_e) * (1.0 - math.exp(-dt / self.params.tau_engine))
        return self._T_e

    def _split(self, T_w_dem: float, omega_e: float, r_g: float, tc_locked: bool) -> tuple[float, float]:
        """(engine torque, wheel brake torque ≥ 0) for a wheel torque demand T_w_dem [N·m]."""
        T0 = float(self.engine.closed_throttle_torque(omega_e))
        T_wot = float(self.engine.full_load_torque(omega_e))
        T_e_dem = float(self.driveline.wheel_to_engine_torque(T_w_dem, r_g))
        if tc_locked:
            if T_e_dem >= T0:
                return min(T_e_dem, T_wot), 0.0
            # closed throttle: engine braking carries T0, the brakes the rest
            return T0, float(self.driveline.engine_to_wheel_torque(T0, r_g)) - T_w_dem
        # open TC: engine braking does not reach the wheels
        if T_w_dem >= 0.0:
            return min(max(T_e_dem, T0), T_wot), 0.0
        return T0, -T_w_dem

    def _idle_guard(self, T_e: float, omega_e: float) -> float:
        T_idle = self.params.K_idle * (self.omega_idle - omega_e)
        return min(max(T_e, T_idle), float(self.engine.full_load_torque(omega_e)))

    def update(self, dt: float, v_ref: float, a_ref: float, v: float, omega_e: float, r_g: float,
               tc_locked: bool) -> DriverOutput:
        """Follow the cycle for one sample of dt [s] (speeds in m/s, ω_e in rad/s, r_g the ratio in use)."""
        p = self.params
        e = v_ref - v
        stopped = v_ref <= 1e-3 and a_ref <= 0.0 and v < p.v_stop
        F_ff = self.road.mass * a_ref + float(self.road.force(v_ref))
        F_max = self.road.mass * p.a_correction_max
        F_pi = self.K_p * e + self.integral
        clamped = abs(F_pi) > F_max and F_pi * e > 0.0
        F = F_ff + min(max(F_pi, -F_max), F_max)
        r_w = self.road.r_wheel
        if stopped:
            self.integral = 0.0
            T_w_dem = -p.brake_hold
        else:
            T_w_dem = F * r_w
        T_e_dem = float(self.driveline.wheel_to_engine_torque(T_w_dem, r_g))
        T_e, T_brake = self._split(T_w_dem, omega_e, r_g, tc_locked)
        saturated = T_e_dem > float(self.engine.full_load_torque(omega_e)) and e > 0.0
        if not stopped and not saturated and not clamped:
            self.integral += self.K_i * e * dt
        T_e = self._engine_response(dt, self._idle_guard(T_e, omega_e))
        throttle = float(self.engine.throttle(T_e, omega_e))
        decel = 0.0 if stopped else T_brake / (self.road.mass * r_w)  # a standstill hold is no deceleration
        return DriverOutput(T_e=T_e, T_brake=T_brake, throttle=throttle, T_e_demand=T_e_dem, brake_decel=decel)

    def pedals(self, dt: float, throttle: float, brake: float, omega_e: float) -> DriverOutput:
        """Pedal-script mode: engine torque from the map at throttle φ, brake = pedal × T_brake_max."""
        T_e = self._engine_response(dt, self._idle_guard(float(self.engine.torque(throttle, omega_e)), omega_e))
        T_brake = brake * self.params.T_brake_max
        return DriverOutput(T_e=T_e, T_brake=T_brake, throttle=float(self.engine.throttle(T_e, omega_e)),
                            T_e_demand=T_e, brake_decel=T_brake / (self.road.mass * self.road.r_wheel))
