"""StrategyCore: TC lock-up, shift modes, variogram, pulley-speed and slip references (§7.1–7.2).

Reads the :class:`Measurement` of sample k (ground truth is not used) and the driver's
:class:`DriverSignals` of the *same* sample k (the driver answers first, see
:class:`~empact_strategy.driver_core.DriverCore`), and answers :class:`References` and a
:class:`TcCommand` stamped t_k:

* the variogram's speed signal: the secondary speed ω_s filtered at 1 Hz (quasi-stationary, §4.3);
* TC: the lock-up strategy (:mod:`empact_strategy.tc`) on the driver's engine-speed estimate ω_e and the
  turbine speed min(ω_p, ω_s / r_g) (a slipping belt — ω_p up, ω_s not — does not close the clutch),
  or the pedal script's schedule;
* shift mode from the driver's throttle φ and braking deceleration a_b (kickdown, emergency braking);
* variogram(φ, ω_s) (φ through ``variogram.throttle_filter_hz``'s low-pass, none by default) → r_g target
  → pulley-speed reference (rate limit per shift mode, 5 Hz
  Butterworth) → r_g,ref, ẋ_p,ref, θ_mp,ref;
* T_p estimate = α_tc(ω_p/ω_e)·T_e with the driver's commanded engine torque T_e (TC torque
  amplification from the plant's ``driveline.tc_alpha`` table when open, 1 when locked); ν_ref from the
  slip strategy (§7.2).

The core is called only at its due samples (every 1/rate_hz); :class:`~empact_strategy.source.DriveCycleSource`
and the ``strategy`` node decide which those are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from empact_msgs_py.types import DriverSignals, Measurement, References, TcCommand
from empact_strategy.config import CycleConfig
from empact_strategy.cycles import PedalScript, audi_a3_script
from empact_strategy.driver_core import lowpass_alpha
from empact_strategy.engine import EngineModel
from empact_strategy.errors import StampError
from empact_strategy.reference import PulleySpeedReference, ShiftModeDetector
from empact_strategy.slipref import PlantTraction, SlipReference
from empact_strategy.tc import TcStrategy, locked_at_start
from empact_strategy.variogram import Variogram
from empact_strategy.vehicle import Driveline

__all__ = ["StrategyAnswer", "StrategyCore"]

F_WS_HZ = 1.0
"""Cut-off of the secondary-speed filter for the variogram [Hz] — assumed (quasi-stationary, §4.3)."""


@dataclass(frozen=True, slots=True)
class StrategyAnswer:
    """The strategy's messages for one sample, all stamped with the measurement's stamp."""

    references: References
    tc: TcCommand


class StrategyCore:
    """Strategy of a drive cycle (see the module docstring).

    ``params`` is the plant's :class:`empact_plant.params.PlantParams`, ``config`` the cycle's
    :class:`~empact_strategy.config.CycleConfig`.
    """

    def __init__(self, params: Any, config: CycleConfig) -> None:
        self.params = params
        self.config = config
        self.rate_hz = config.rate_hz
        self.dt = config.dt
        geometry = params.geometry
        self.driveline = Driveline.from_params(params, config.road_load)
        self.engine = EngineModel(config.engine)
        self.variogram = Variogram(self.engine, self.driveline, config.variogram)
        self.reference = PulleySpeedReference(geometry, params.actuation.r_p, self.rate_hz, config.reference)
        self.shift_mode = ShiftModeDetector(config.shift_mode)
        traction = getattr(params, "traction", None)
        self.slip = SlipReference(geometry, params.actuation.r_s, config.slip,
                                  PlantTraction(traction) if traction is not None else None)
        self.tc = TcStrategy(config.tc)
        script: PedalScript | None = audi_a3_script() if config.cycle == "audi-a3" else None
        self.tc_schedule: tuple[float, float] | None = script.tc_locked_between if script is not None else None
        """The pedal script's lock-up interval [s] (``None``: the lock-up strategy decides)."""
        dl = getattr(params, "driveline", None)
        self._tc_table = (np.asarray(dl.tc_r), np.asarray(dl.tc_alpha)) if dl is not None else None
        self._a_ws = lowpass_alpha(F_WS_HZ, self.dt)
        f_phi = config.variogram.throttle_filter_hz
        self._a_phi = lowpass_alpha(f_phi, self.dt) if f_phi > 0.0 else None  # None: the throttle as is
        self.reset()

    def reset(self) -> None:
        """Back to t = 0 (the first update initializes the filters from its measurement)."""
        self._started = False
        self.shift_mode.reset()
        self.tc.reset(False)
        self._w_s = 0.0
        self._phi: float | None = None  # the variogram's throttle; the first driver sample starts the filter
        self._r_g = 1.0
        self._answer: References | None = None
        self.last_stamp_ns = -1
        """Stamp of the last sample answered (-1: none yet)."""

    def _start(self, m: Measurement) -> None:
        self._w_s = m.omega_s
        r_g = self.reference.map.r_g_of(m.theta_mp / self.params.actuation.r_p)
        self.reference.reset(r_g)
        self._r_g = r_g
        self.tc.reset(locked_at_start(self.config.tc, m.omega_d, m.omega_p))
        self._started = True

    def _tc_state(self, t: float, w_e: float, m: Measurement) -> bool:
        # turbine speed for closing: the lower of the measured ω_p and the kinematic ω_s / r_g, so that a
        # slipping belt (ω_p up, ω_s not) does not close the clutch
        w_turbine = min(m.omega_p, self._w_s / self._r_g)
        locked = self.tc.update(self.dt, w_e, w_turbine)
        if self.tc_schedule is not None:
            lo, hi = self.tc_schedule
            return lo <= t < hi
        return locked

    def _T_p_estimate(self, T_e: float, m: Measurement, tc_locked: bool) -> float:
        if tc_locked or self._tc_table is None:
            return T_e
        r_tc = m.omega_p / m.omega_d if m.omega_d > 1.0 else 0.0
        return T_e * float(np.interp(r_tc, *self._tc_table))

    def update(self, measurement: Measurement, driver: DriverSignals) -> StrategyAnswer:
        """Answer the measurement of a due sample from the driver's signals of the same sample.

        Driver signals of any other stamp raise :class:`StampError`: the strategy never answers from a
        stale or a future driver sample.
        """
        m = measurement
        if driver.stamp_ns != m.stamp_ns:
            raise StampError("driver signals", driver.stamp_ns, m.stamp_ns,
                             "the strategy answers from the driver's signals of the same sample")
        if not self._started:
            self._start(m)
        t = m.stamp_s
        self._w_s += self._a_ws * (m.omega_s - self._w_s)
        tc_locked = self._tc_state(t, driver.omega_e, m)
        mode = self.shift_mode.update(self.dt, driver.throttle, driver.a_brake)
        phi = driver.throttle
        if self._a_phi is not None and self._phi is not None:
            phi = self._phi + self._a_phi * (phi - self._phi)
        self._phi = phi
        r_target = float(self.variogram.ratio_reference(phi, self._w_s))
        ref = self.reference.update(self.dt, r_target, mode)
        self._r_g = ref.r_g_ref
        T_p = self._T_p_estimate(driver.T_e, m, tc_locked)
        nu_ref = self.slip.reference(ref.r_g_ref, T_p)
        stamp = m.stamp_ns
        self.last_stamp_ns = stamp
        references = References(stamp_ns=stamp, r_g_ref=ref.r_g_ref, x_p_dot_ref=ref.x_p_dot_ref,
                                theta_mp_ref=ref.theta_mp_ref, nu_ref=nu_ref, T_p_est=T_p, T_ice=driver.T_e,
                                tc_locked=tc_locked, shift_mode=ref.mode)
        self._answer = references
        return StrategyAnswer(references=references, tc=TcCommand(stamp_ns=stamp, lock=tc_locked))

    def snapshot(self) -> dict[str, Any]:
        """Modes for ``/diagnostics``: TC state and its source, shift mode, ratio and slip references."""
        refs = self._answer
        if refs is None:
            return {"tc_strategy": "schedule" if self.tc_schedule is not None else "lock-up"}
        return {"tc_locked": refs.tc_locked, "tc_strategy": "schedule" if self.tc_schedule is not None else "lock-up",
                "shift_mode": refs.shift_mode.name, "r_g_ref": f"{refs.r_g_ref:.4f}", "nu_ref": f"{refs.nu_ref:.4f}"}
