"""K3 switching rules, thesis §6.3 and the chapter 7 introduction.

Four strategies (§6.3): ``none`` (never switched), ``off-tp20`` / ``off-tp30`` (whole K3 off for
T_p < 20 / 30 N·m), ``integrator`` (only the integrator state is held, when ẋ_p,ref < −2 mm/s or
|T_ICE| < 20 N·m). Whatever the strategy, K3 is off below ω_s = 10 rad/s (slip is undefined near
standstill, App. B.2), with a small hysteresis.
"""

from __future__ import annotations

from dataclasses import dataclass

from empact_control.config import ControllerConfig

__all__ = ["SlipSwitch", "SwitchState"]


@dataclass(frozen=True, slots=True)
class SwitchState:
    """What K3 may do in this sample and why."""

    enabled: bool
    """K3 feedback active (if ``False`` K3 outputs the clamping feedforward only)."""
    integrate: bool
    """K3 integrator may move (if ``False`` it is held)."""
    reason: str
    """Human-readable cause of the current mode (for /diagnostics)."""


class SlipSwitch:
    """Decides K3's mode from the references and the measured ω_s.

    Reads: References.x_p_dot_ref, T_ice, T_p_est; Measurement.omega_s. Writes: :class:`SwitchState`.
    """

    def __init__(self, cfg: ControllerConfig) -> None:
        self.cfg = cfg
        self._speed_ok = False

    def reset(self) -> None:
        """Back to the initial state (speed condition re-evaluated without hysteresis memory)."""
        self._speed_ok = False

    def __call__(self, *, x_p_dot_ref: float, T_ice: float, T_p_est: float, omega_s: float) -> SwitchState:
        """The mode for one sample."""
        cfg = self.cfg
        w = abs(omega_s)
        if self._speed_ok:
            self._speed_ok = w >= cfg.omega_s_off
        else:
            self._speed_ok = w >= cfg.omega_s_off + cfg.omega_s_hysteresis
        if not self._speed_ok:
            return SwitchState(False, False, f"off: |ω_s| = {w:.1f} rad/s below {cfg.omega_s_off:g} rad/s")
        if cfg.strategy == "none":
            return SwitchState(True, True, "on (no switching)")
        if cfg.strategy in ("off-tp20", "off-tp30"):
            limit = 20.0 if cfg.strategy == "off-tp20" else 30.0
            if T_p_est < limit:
                return SwitchState(False, False, f"off: T_p = {T_p_est:.1f} N·m below {limit:g} N·m")
            return SwitchState(True, True, "on")
        # integrator switching
        if x_p_dot_ref < cfg.x_p_dot_hold:
            return SwitchState(True, False, f"integrator held: ẋ_p,ref = {x_p_dot_ref * 1e3:.2f} mm/s")
        if abs(T_ice) < cfg.T_ice_hold:
            return SwitchState(True, False, f"integrator held: |T_ICE| = {abs(T_ice):.1f} N·m")
        return SwitchState(True, True, "on")
