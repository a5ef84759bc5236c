"""The three discrete controllers of the CVT component controller (§4.3, §5.4.1, §6.1–6.3), at 1 kHz.

Each is an object with ``reset()``, ``set_reference(refs)``, ``update(t, measurement) -> command``,
``safe(t) -> command`` (watchdog safe state) and ``snapshot()``; they run identically in the ROS nodes,
the batch runner and the tests. The continuous designs are in :mod:`empact_control.design`, discretized
with Tustin + prewarping (:func:`empact_control.lti.discretize`).

Bumpless transfer: every (re)activation starts from the controller's last output (the integrator state
is initialized so that the first output equals it); switching K3 off fades its feedback part to zero
over ``fade_s``; holding the integrator freezes its state, so the output stays continuous.

Clamping floor (thesis §1.3, §6.3, eq. 3.24): once the slip is far beyond the traction peak (the slip alarm of
:class:`~empact_control.watchdog.SlipMonitor`, until the slip is back below the peak), neither K3's command nor
K2's with K3's previous one takes the secondary clamping below the force that carries |T_p,est| at the peak; an
alarm longer than §4.2's short slip events is a slip error (ERROR), recovered from at the safety clamping.
"""

from __future__ import annotations

import math
from typing import Any

from empact_control.config import ControllerConfig
from empact_control.design import k1_design, k2_design, k3_design
from empact_control.estimator import Estimator
from empact_control.feedforward import ClampingFeedforward, TractionCurve
from empact_control.lti import DiscreteController, discretize
from empact_control.scheduling import GainSchedule
from empact_control.switching import NOT_STARTED, SlipSwitch, SwitchState, speed_ok, unregulated
from empact_control.watchdog import SlipMonitor
from empact_msgs_py.types import Measurement, References
from empact_plant import geometry
from empact_plant.params import PlantParams

__all__ = ["STOP_BAND_RAD", "STOP_RELEASE_WINDOW_S", "RatioController", "SlipController", "VelocityController"]

STOP_BAND_RAD = 1e-3
"""θ_mp,ref within this of an end stop's counts as at the stop [rad] (assumed: far above the rounding of the
reference chain, far below the ≈ 0.15 rad the reference generator rings by at a stop)."""

STOP_RELEASE_WINDOW_S = 0.5
"""After θ_mp,ref leaves an end stop, K1 releases the push into it only if the reference is
``k1_stop_release`` away within this time [s] (assumed: a shift from the stop at 4 mm/s covers 1 rad in
≈ 15 ms plus the reference filter's lag; a reference that creeps away slower is followed by the integrator,
whose push has then unwound by itself)."""


def _held_torque(held: float, T_p_est: float, alarm: bool) -> float:
    """|T_p| [N·m] the clamping floor carries while the slip alarm stands: the largest |T_p,est| since it was raised
    (a T_p estimated from the drive torque falls as the belt slips, and so would the floor); 0 without an alarm."""
    return max(held, abs(T_p_est)) if alarm else 0.0


class _Base:
    """Shared bits: the discrete loop, its limits and bumpless re-initialization."""

    name = "controller"

    def __init__(self, ctrl: DiscreteController, u_min: float, u_max: float) -> None:
        self.ctrl = ctrl
        self.u_min = u_min
        self.u_max = u_max
        self.u = 0.0
        self.e = 0.0
        self.in_safe = False
        self.t = 0.0

    def _bumpless(self, u_now: float, e: float, gain: float, offset: float = 0.0) -> None:
        """Reset the state so that the next output for error ``e`` equals ``u_now``."""
        r = self.ctrl.realization
        self.ctrl.reset(0.0)
        direct = gain * (r.D + r.k_i * r.T_w / 2.0) * e
        self.ctrl.x_i = u_now - offset - direct if r.k_i else 0.0

    def _common(self) -> dict[str, Any]:
        return {"u": self.u, "e": self.e, "x_i": self.ctrl.x_i, "saturated": self.ctrl.saturated,
                "safe": self.in_safe, "t": self.t}


class RatioController(_Base):
    """K1: primary servo angle θ_mp → primary servo torque T_mp (§5.4.1, §6.1.1).

    Reads: References.theta_mp_ref, x_p_dot_ref; Measurement.theta_mp. Writes: PrimaryServoCommand.T [N·m].
    Error e = θ_mp,ref − θ_mp [rad]; output = velocity feedforward (``k1_velocity_ff``, ``k1_velocity_ff_up``
    for up-shifts) + mass feedforward (``k1_accel_ff``) + K1(e), saturated
    at ±T_max of the primary servo with conditional-integration anti-windup. The integrator's push into a
    mechanical end stop fades out once θ_mp,ref has left the stop by ``k1_stop_release`` (:meth:`_end_stop`);
    while the reference is parked there, it is held to ``k1_stop_push`` × |T_p,est|.
    """

    name = "ratio_controller"

    def __init__(self, params: PlantParams, cfg: ControllerConfig) -> None:
        self.design = k1_design(cfg)
        self.realization = discretize(self.design, cfg.dt, cfg.prewarp_hz)
        limit = params.servo_p.T_max
        super().__init__(DiscreteController(self.realization), -limit, limit)
        self.theta_mp_ref = math.nan
        self.ff_gain = cfg.k1_velocity_ff * params.actuation.r_p
        self.ff_gain_up = (cfg.k1_velocity_ff_up or cfg.k1_velocity_ff) * params.actuation.r_p
        self.ff = 0.0
        self.accel_gain = cfg.k1_accel_ff * params.actuation.r_p
        self.accel_ff = 0.0
        self._v_ref: tuple[int, float] | None = None  # (stamp [ns], ẋ_p,ref [m/s]) of the last reference
        self._refs: References | None = None
        # θ_mp,ref at the two end stops [rad], as the reference generator computes it (geometry, eq. 3.7-3.9)
        g, r_p = params.geometry, params.actuation.r_p
        lo, hi = (float(geometry.positions_from_ratio(g, r)[0]) * r_p for r in (g.r_g_min, g.r_g_max))
        self._stops = (min(lo, hi), max(lo, hi))
        # the release acts on the integrator state: a design without one (an exported H∞ K1) has none to release
        self._stop_release = cfg.k1_stop_release if self.realization.k_i else 0.0
        self._stop_window_ns = round(STOP_RELEASE_WINDOW_S * 1e9)
        self._fade_n = cfg.fade_samples
        self.end_stop = 0  # −1 / +1: θ_mp,ref at the lower / upper stop, 0: away from both
        self._left_ns = -1  # stamp at which θ_mp,ref left the stop's band (−1: it has not)
        self._release_left = 0
        self._release = 0.0  # the integrator torque being faded out [N·m]
        self._push_per_tp = cfg.k1_stop_push
        self.push_limit = math.inf  # the integrator's torque into a parked stop may not exceed this [N·m]
        self._push_decay = math.exp(-cfg.dt / cfg.fade_s)

    def reset(self) -> None:
        """Zero state, output and reference."""
        self.ctrl.reset()
        self.u = self.e = 0.0
        self.in_safe = False
        self.theta_mp_ref = math.nan
        self.end_stop = 0
        self._left_ns = -1
        self._release_left = 0
        self.accel_ff = 0.0
        self._v_ref = None
        self._refs = None
        self.push_limit = math.inf

    def set_reference(self, refs: References) -> None:
        """Take θ_mp,ref [rad] and ẋ_p,ref from the references (a non-finite reference means "no command").

        The same references object again (the nodes hand the latest one over every sample, the batch runner
        once per reference) changes nothing, so both run K1 identically."""
        if refs is self._refs:
            return
        self._refs = refs
        self.theta_mp_ref = float(refs.theta_mp_ref)
        v = float(refs.x_p_dot_ref)
        self.ff = (self.ff_gain_up if v > 0.0 else self.ff_gain) * v if math.isfinite(v) else 0.0
        if self.accel_gain:
            self.ff += self._accel(refs.stamp_ns, v)
        if self._stop_release and math.isfinite(self.theta_mp_ref):
            self._end_stop(self.theta_mp_ref, refs.stamp_ns)
            self.push_limit = self._push_per_tp * abs(float(refs.T_p_est)) if self._push_per_tp else math.inf

    def _accel(self, stamp_ns: int, v: float) -> float:
        """Mass feedforward [N·m] from ẋ_p,ref differenced against the previous reference: none for the first
        one or after a gap of more than 0.1 s (a reference stream that restarts); a reference with the
        previous one's stamp keeps the previous term (nothing to difference over)."""
        last = self._v_ref
        if last is not None and stamp_ns == last[0]:
            return self.accel_ff
        self._v_ref = (stamp_ns, v) if math.isfinite(v) else None
        self.accel_ff = 0.0
        if last is not None and self._v_ref is not None:
            dt = (stamp_ns - last[0]) * 1e-9
            if 0.0 < dt <= 0.1:
                self.accel_ff = self.accel_gain * (v - last[1]) / dt
        return self.accel_ff

    def _end_stop(self, ref: float, stamp_ns: int) -> None:
        """Track whether θ_mp,ref sits at an end stop; when it leaves one, fade out an integrator pushing into it.

        At the stop the servo cannot reach the rigid θ_mp,ref (the worm and the stop carry the clamping), so
        the integrator winds up into the stop and would have to swing back through that torque when the
        next shift starts. While the reference stays at the stop the push is kept (it adds clamping), up to
        ``push_limit`` (:meth:`_limit_push`). Once the
        reference is ``k1_stop_release`` away within :data:`STOP_RELEASE_WINDOW_S` of leaving the stop, the
        whole integrator, if it pushes into the stop, fades to zero over ``fade_s``, so the shift starts from zero
        integrator torque instead. The reference generator rings by ≈ 0.15 rad at a stop, below the release; a
        reference that creeps away more slowly than the window is followed by the integrator itself.
        """
        lo, hi = self._stops
        if ref <= lo + STOP_BAND_RAD:
            self.end_stop, self._left_ns = -1, -1
        elif ref >= hi - STOP_BAND_RAD:
            self.end_stop, self._left_ns = 1, -1
        elif self.end_stop:
            if self._left_ns < 0:
                self._left_ns = stamp_ns
            if min(ref - lo, hi - ref) > self._stop_release:
                push = self.ctrl.x_i * self.end_stop  # > 0: the integrator pushes into the stop just left
                self.end_stop = 0
                if push > 0.0:
                    self._release, self._release_left = self.ctrl.x_i, self._fade_n
                    self.ctrl.x_i = 0.0  # the rest of it is carried as an offset while it fades
            elif stamp_ns - self._left_ns > self._stop_window_ns:
                self.end_stop = 0

    def update(self, t: float, meas: Measurement) -> float:
        """T_mp [N·m] for the measurement answered at time ``t`` [s]."""
        self.t = t
        if not math.isfinite(self.theta_mp_ref):
            return self.safe(t)
        e = self.theta_mp_ref - meas.theta_mp
        if self.in_safe:
            self._bumpless(self.u, e, 1.0, offset=self.ff)
            self.in_safe = False
        self.e = e
        offset = self.ff
        if self._release_left:
            self._release_left -= 1
            offset += self._release * self._release_left / self._fade_n
        before = self.ctrl.x_i
        self.u = self.ctrl.step(e, u_min=self.u_min, u_max=self.u_max, offset=offset)
        if self.end_stop and self._left_ns < 0:  # parked: within the stop's band (not leaving it)
            self._limit_push(before)
        return self.u

    def _limit_push(self, before: float) -> None:
        """Hold the integrator's push into the parked stop to ``push_limit``: it does not integrate beyond the
        limit, and an excess it already has (the limit falls when |T_p,est| does) decays with the time constant
        ``fade_s``, so the torque does not step. Only while θ_mp,ref is within the stop's band: once it leaves,
        the integrator tracks as K1's own (and the release of :meth:`_end_stop` takes over)."""
        s, limit = self.end_stop, self.push_limit
        push = self.ctrl.x_i * s
        if push > limit:
            held = min(push, max(before * s, limit))
            self.ctrl.x_i = s * (limit + (held - limit) * self._push_decay)

    def preset(self, T: float) -> None:
        """Start bumplessly from the torque T_mp [N·m] that holds the plant: the integrator carries it."""
        self.ctrl.x_i = float(T)
        self.u = float(T)

    def safe(self, t: float) -> float:
        """Safe state: primary torque zero (an end-stop release under way ends: re-entry is bumpless from 0)."""
        self.t = t
        self.in_safe = True
        self.u = 0.0
        self._release_left = 0
        return 0.0

    def snapshot(self) -> dict[str, Any]:
        """Mode, reference and state for /diagnostics and logs."""
        return {"theta_mp_ref": self.theta_mp_ref, "T_mp_ff": self.ff, "T_mp_accel_ff": self.accel_ff,
                "end_stop": self.end_stop, "stop_push_limit": self.push_limit,
                "stop_release_left": self._release_left, **self._common()}


class VelocityController(_Base):
    """K2: secondary servo speed ω_ms → secondary servo torque T_ms (K2 part), §5.4.1.

    Reads: References.theta_mp_ref, x_p_dot_ref (→ ω_ms,ref, eq. 3.28/4.2), T_p_est, r_g_ref; Measurement.omega_ms
    (and θ_mp, θ_ms, ω_p, ω_s → ν̂, §4.1); K3's previous command. Writes: SecondaryServoCommand.T [N·m].
    Error e = ω_ms,ref − ω_ms [rad/s]. No integral action.

    K2 fills in for K3 (:meth:`_fill`): while its slip alarm stands (ν̂ far beyond the traction peak, until back
    below it) its command is at least the torque-carrying floor less K3's previous command, during a slip error
    the recovery clamping less it, so a K3 command stuck low or K2's own filters cannot take the clamping below.
    """

    name = "velocity_controller"

    def __init__(self, params: PlantParams, cfg: ControllerConfig, estimator: Estimator | None = None, *,
                 feedforward: ClampingFeedforward | None = None, mu: TractionCurve | None = None) -> None:
        self.design = k2_design(cfg)
        self.realization = discretize(self.design, cfg.dt, cfg.prewarp_hz)
        limit = params.servo_s.T_max
        super().__init__(DiscreteController(self.realization), -limit, limit)
        self.cfg = cfg
        self.estimator = estimator if estimator is not None else Estimator(params)
        self.feedforward = feedforward if feedforward is not None else ClampingFeedforward(params, cfg, mu)
        self.monitor = SlipMonitor(factor=cfg.slip_error_factor, samples=round(cfg.slip_error_time_s / cfg.dt))
        self.compliance = cfg.k2_clamping_compliance
        self.dt = cfg.dt
        self._k3_range = (cfg.T_ms_min, limit)
        self.reset()

    def reset(self) -> None:
        """Zero state, output and reference."""
        self.ctrl.reset()
        self.u = self.e = 0.0
        self.in_safe = False
        self.omega_ms_ref = 0.0
        self._ref_key: tuple[float, float] | None = None
        self._clamp_prev: float | None = None
        self.omega_clamp = 0.0
        self.T_k3: float | None = None  # K3's previous command as it came [N·m] (clipped to the servo's range)
        self.T_p_est = 0.0
        self.r_g_ref = 1.0
        self._floor_key: float | None = None
        self._alarm_nu = 0.0
        self._nu_peak = 1.0
        self.nu_hat = 0.0
        self.fill = 0.0
        self.T_hold = 0.0
        self.monitor.reset()

    def set_clamping_command(self, T_ms_k3: float) -> None:
        """The slip controller's latest command [N·m] (``/empact/slip_controller/command``): its rate times
        ``k2_clamping_compliance`` is the servo speed a clamping change needs, added to ω_ms,ref.

        The rate is taken of the command within K3's own range [``T_ms_min``, T_max], so no value, whatever its
        source, winds K2's filters beyond what K3 itself could command; a non-finite one is ignored."""
        T = float(T_ms_k3)
        if T - T != 0.0:  # not finite
            return
        lo, hi = self._k3_range
        self.T_k3 = T if -hi <= T <= hi else math.copysign(hi, T)
        T = min(max(T, lo), hi)
        if self._clamp_prev is not None and self.compliance:
            self.omega_clamp = self.compliance * (T - self._clamp_prev) / self.dt
        self._clamp_prev = T

    def set_reference(self, refs: References) -> None:
        """ω_ms,ref = r_s (f(x_p) − 1) ẋ_p,ref [rad/s] from the ratio trajectory."""
        key = (refs.theta_mp_ref, refs.x_p_dot_ref)  # ω_ms,ref is a pure function of the two
        T_p, r_g = float(refs.T_p_est), float(refs.r_g_ref)
        if math.isfinite(T_p) and math.isfinite(r_g):
            self.T_p_est, self.r_g_ref = T_p, r_g
        if key == self._ref_key:
            return
        if math.isfinite(refs.theta_mp_ref):
            self.omega_ms_ref = self.estimator.omega_ms_ref(refs.theta_mp_ref, refs.x_p_dot_ref)
        else:
            self.omega_ms_ref = 0.0
        self._ref_key = key

    def update(self, t: float, meas: Measurement) -> float:
        """K2's T_ms contribution [N·m]."""
        self.t = t
        e = self.omega_ms_ref + self.omega_clamp - meas.omega_ms
        if self.in_safe:
            self.ctrl.reset()
            self.in_safe = False
        self.e = e
        u = self.ctrl.step(e, u_min=self.u_min, u_max=self.u_max)
        self.fill = self._fill(meas)
        if u < self.fill:
            # K2's filters would pull the clamping below the floor: restart them from zero (K2 has no
            # integrator to keep), so that they do not wind against K3 while the floor holds them
            self.ctrl.reset()
            u = self.fill
        self.u = u
        return u

    def _fill(self, meas: Measurement) -> float:
        """The least K2 command [N·m] that, with K3's previous command, gives the clamping floor: the torque-
        carrying floor while the slip alarm stands, the recovery clamping during a slip error (both of
        :class:`~empact_control.feedforward.ClampingFeedforward`, at the held |T_p,est|), ≤ T_max; −∞ without an
        alarm or a K3 command."""
        if self.r_g_ref != self._floor_key:
            self._nu_peak = self.feedforward.peak_slip(self.r_g_ref)
            self._alarm_nu = self.monitor.factor * self._nu_peak
            self._floor_key = self.r_g_ref
        nu = abs(self.estimator.nu(meas.theta_mp, meas.theta_ms, meas.omega_p, meas.omega_s))
        self.nu_hat = nu
        monitor = self.monitor
        if not monitor.alarm and nu <= self._alarm_nu:  # the per-sample path: no alarm, none to raise
            self.T_hold = 0.0
            return -math.inf
        # ν̂ is defined while the variator turns (K3's speed condition, :mod:`empact_control.switching`)
        active = max(abs(meas.omega_s), abs(meas.omega_p) * self.r_g_ref) >= self.cfg.omega_s_off
        if not monitor.update(nu, self._nu_peak, active):
            self.T_hold = 0.0
            return -math.inf
        self.T_hold = T = _held_torque(self.T_hold, self.T_p_est, True)
        if self.T_k3 is None:
            return -math.inf
        if self.monitor.error:
            floor = self.feedforward.recovery(T, self.r_g_ref, nu)
        elif self.cfg.carry_factor:
            floor = self.feedforward.carry(T, self.r_g_ref)
        else:
            return -math.inf
        return min(floor - self.T_k3, self.u_max)

    def preset(self, T: float) -> None:
        """K2 has no integral action: nothing to preset (kept for a uniform controller interface)."""
        del T

    def safe(self, t: float) -> float:
        """Safe state: no velocity feedback (the clamping is held by K3's safe torque)."""
        self.t = t
        self.in_safe = True
        self.u = 0.0
        return 0.0

    def snapshot(self) -> dict[str, Any]:
        """Reference, state, the floor K2 fills to and the slip error (``''`` if none) for /diagnostics and logs."""
        return {"omega_ms_ref": self.omega_ms_ref, "T_ms_fill": self.fill, "nu_hat": self.nu_hat,
                "slip_error": self.monitor.reason, **self._common()}


class SlipController(_Base):
    """K3: estimated slip |ν̂| → secondary servo torque T_ms, plus the clamping feedforward (§4.3, §6).

    Reads: References.nu_ref, r_g_ref, x_p_dot_ref, T_p_est, T_ice; Measurement.theta_mp, theta_ms,
    omega_p, omega_s (→ ν̂, §4.1). Writes: SecondaryServoCommand.T [N·m] = T_ms,ff + K3 feedback,
    saturated at [T_ms,min, T_max]. Error e = |ν̂| − ν_ref [-] (more slip asks for more clamping).
    Scheduled gain g_K3(ν_ref, r_g,ref) (§6.2); switching per :class:`SlipSwitch` (§6.3). Above
    ν_ref + ``slip_guard_band`` a slip guard adds to the linear K3 (:meth:`_guard`; not in the thesis).
    While the slip alarm stands (:class:`SlipMonitor`) the command is at least the torque-carrying floor
    (:meth:`ClampingFeedforward.carry`); a slip error raises the clamping floor to the
    recovery clamping (:meth:`ClampingFeedforward.recovery`) within ``fade_s``, and once it clears the floor
    decays at ``safe_rate`` with K3's integrator taking over the clamping held (bumpless, as off the safety floor).
    """

    name = "slip_controller"

    def __init__(self, params: PlantParams, cfg: ControllerConfig, *, mu: TractionCurve | None = None,
                 estimator: Estimator | None = None, feedforward: ClampingFeedforward | None = None) -> None:
        self.cfg = cfg
        self.design = k3_design(cfg)
        self.realization = discretize(self.design, cfg.dt, cfg.prewarp_hz)
        super().__init__(DiscreteController(self.realization), cfg.T_ms_min, params.servo_s.T_max)
        self.estimator = estimator if estimator is not None else Estimator(params)
        self.feedforward = feedforward if feedforward is not None else ClampingFeedforward(params, cfg, mu)
        self.monitor = SlipMonitor(factor=cfg.slip_error_factor, samples=round(cfg.slip_error_time_s / cfg.dt))
        self._recover_step = params.servo_s.T_max * cfg.dt / cfg.fade_s  # the whole torque range in fade_s
        self.schedule = GainSchedule(cfg)
        self.switch = SlipSwitch(cfg)
        self.reset()

    def reset(self) -> None:
        """Zero state; K3 starts off and switches on bumplessly from the feedforward."""
        self.ctrl.reset()
        self.switch.reset()
        self.u = self.e = 0.0
        self.in_safe = False
        self.enabled = False
        self.nu_ref = 0.0
        self.r_g_ref = 1.0
        self.x_p_dot_ref = 0.0
        self.T_p_est = 0.0
        self.T_ice = 0.0
        self.ff = 0.0
        self.gain = 1.0
        self.nu_hat = 0.0
        self._mode = NOT_STARTED
        self._state: SwitchState | None = None
        self._fade_from = 0.0
        self._fade_left = 0
        self._leak = 0.0
        self._ff_key: tuple[float, float, float] | None = None
        self._ff_value = 0.0
        self._safe_value = 0.0
        self._gain_value = 1.0
        self.floor = 0.0
        self.guard = 0.0
        self._floored = False
        self._nu_peak = 1.0
        self._alarm_nu = 0.0
        self.carry = 0.0
        self.T_hold = 0.0
        self.monitor.reset()

    def set_reference(self, refs: References) -> None:
        """Slip and ratio references, the T_p estimate and T_ICE for feedforward, scheduling, switching."""
        self.nu_ref = float(refs.nu_ref)
        self.r_g_ref = float(refs.r_g_ref)
        self.x_p_dot_ref = float(refs.x_p_dot_ref)
        self.T_p_est = float(refs.T_p_est)
        self.T_ice = float(refs.T_ice)

    def update(self, t: float, meas: Measurement) -> float:
        """T_ms [N·m] = feedforward + scheduled, switched K3 feedback."""
        self.t = t
        cfg = self.cfg
        omega_s = meas.omega_s
        nu_hat = self.estimator.nu(meas.theta_mp, meas.theta_ms, meas.omega_p, omega_s)
        self.nu_hat = nu_hat
        T_p_est, nu_ref, r_g_ref = self.T_p_est, self.nu_ref, self.r_g_ref
        key = (T_p_est, nu_ref, r_g_ref)
        if key != self._ff_key:  # both are pure functions of the references, which change at the source's rate
            self._ff_value = self.feedforward(T_p_est, nu_ref, r_g_ref)
            self._safe_value = self.feedforward.safe(T_p_est, r_g_ref)
            self._gain_value = self.schedule(nu_ref, r_g_ref)
            self._nu_peak = self.feedforward.peak_slip(r_g_ref)
            self._alarm_nu = self.monitor.factor * self._nu_peak
            self._ff_key = key
        ff = self.ff = self._ff_value
        k = self._gain_value
        if cfg.k3_speed_scale_omega_p > 0.0:  # the slip dynamics scale with 1/ω_p (App. B.2)
            k *= min(1.0, abs(meas.omega_p) / cfg.k3_speed_scale_omega_p)
        self.gain = k
        e = abs(nu_hat) - abs(nu_ref)
        self.e = e
        # the variator's speed: a stopped secondary under a turning primary is gross slip, not standstill
        w_variator = max(abs(omega_s), abs(meas.omega_p) * r_g_ref)
        mode = self.switch.mode(self.x_p_dot_ref, self.T_ice, T_p_est, w_variator)
        enabled, integrate = mode[0], mode[1]
        # a slip far beyond the traction peak (ν̂ defined while the variator turns): recover at the safety clamping
        monitor = self.monitor
        if monitor.alarm or abs(nu_hat) > self._alarm_nu:
            alarm = monitor.update(abs(nu_hat), self._nu_peak, speed_ok(mode))
        else:  # the per-sample path: no alarm, none to raise
            alarm = False
        error = monitor.error
        self.T_hold = T_held = _held_torque(self.T_hold, T_p_est, alarm)
        # conventional safety floor where slip is not regulated, moving at safe_rate (no torque step); during a
        # slip error it rises to the recovery clamping within fade_s
        free = not unregulated(mode)
        floored = not free or error
        target = 0.0 if free else self._safe_value
        if error:
            target = max(target, self.feedforward.recovery(T_held, r_g_ref, nu_hat))
        if floored and not self._floored:
            self.floor = min(self.u, target)
        step = cfg.safe_rate * cfg.dt
        up = self._recover_step if error else step
        self.floor = floor = min(max(target, self.floor - step), self.floor + up)
        # the belt far beyond the traction peak: not below the clamping that carries T_p there (no fade below it)
        carry = self.feedforward.carry(T_held, r_g_ref) if alarm else 0.0
        self.carry = carry
        leaving_floor = self._floored and not floored
        self._floored = floored
        if self.in_safe:
            self.in_safe = False
            self.enabled = False  # re-enter below bumplessly from the safe torque
        was_enabled = self.enabled
        if enabled and not was_enabled:
            self._bumpless(self.u, e, k, offset=ff)
            self._fade_left = 0
        if not enabled and was_enabled:
            self._fade_from = self.u - max(ff, floor)
            self._fade_left = cfg.fade_samples
        prev = self._mode
        if enabled and not integrate and (prev[1] or not prev[0]):
            self._leak = abs(self.ctrl.x_i) * cfg.dt / cfg.fade_s
        self.enabled = enabled
        self._mode = mode
        self._state = None
        if enabled and leaving_floor and integrate:
            # leaving the safety floor with the integrator free: move the integrator so that K3 goes on from
            # the clamping it holds (its own output lay below the floor), instead of dropping to it
            u_r, u_i = self.ctrl.peek(e, k)
            below = (self.u - self.guard) - (ff + u_r + u_i)  # the clamping held, without the guard's term
            if below > 0.0:
                self.ctrl.x_i += below
        if enabled:
            self.u = self.ctrl.step(e, gain=k, integrate=integrate,
                                    u_min=min(max(self.u_min, floor, carry), self.u_max), u_max=self.u_max, offset=ff)
            if not integrate and cfg.integrator_reset:
                x = self.ctrl.x_i
                self.ctrl.x_i = math.copysign(max(abs(x) - self._leak, 0.0), x)
            self.guard = self._guard(e, meas.omega_p, integrate)
        else:
            self.guard = 0.0
            fb = 0.0
            if self._fade_left > 0:
                self._fade_left -= 1
                fb = self._fade_from * self._fade_left / cfg.fade_samples
            self.u = min(max(max(ff, floor) + fb, carry, self.u_min), self.u_max)
        return self.u

    def _guard(self, e: float, omega_p: float, integrate: bool) -> float:
        """Slip guard (``slip_guard_*`` of :class:`ControllerConfig`): above ν_ref + band, an unfiltered
        proportional clamping torque on the excess slip, and K3's integrator charged with it (while it
        runs) so the clamping raised is kept after the burst. Adds to ``self.u``; returns what it added."""
        cfg = self.cfg
        excess = e - cfg.slip_guard_band
        if excess <= 0.0 or abs(omega_p) < cfg.slip_guard_min_omega_p:
            return 0.0
        charge = 0.0
        if integrate and cfg.slip_guard_integral > 0.0 and abs(self.x_p_dot_ref) <= cfg.slip_guard_shift_rate:
            charge = min(cfg.slip_guard_integral * excess * cfg.dt, max(self.u_max - self.u, 0.0))
            self.ctrl.x_i += charge
        u = min(self.u + charge + cfg.slip_guard_gain * excess, self.u_max)
        if u >= self.u_max:
            self.ctrl.saturated = True
        added = u - self.u
        self.u = u
        return added

    @property
    def state(self) -> SwitchState:
        """The switching mode of the last sample, with its reason (formatted on demand)."""
        if self._state is None:
            self._state = self.switch.state_of(self._mode)
        return self._state

    def preset(self, T: float) -> None:
        """Start bumplessly from the clamping torque T_ms [N·m] that holds the plant."""
        self.u = float(T)
        self.guard = 0.0

    def safe(self, t: float) -> float:
        """Safe state: hold the clamping at ``T_ms_safe``."""
        self.t = t
        self.in_safe = True
        self.enabled = False
        self.guard = 0.0
        self.u = min(self.cfg.T_ms_safe, self.u_max)
        return self.u

    def snapshot(self) -> dict[str, Any]:
        """Mode (on/off/integrator held and why), gain, feedforward and state."""
        return {"enabled": self.enabled, "integrate": self.state.integrate, "mode": self.state.reason,
                "g_K3": self.gain, "T_ms_ff": self.ff, "T_ms_floor": self.floor, "T_ms_guard": self.guard,
                "T_ms_carry": self.carry, "nu_hat": self.nu_hat, "nu_ref": self.nu_ref,
                "slip_error": self.monitor.reason, **self._common()}
