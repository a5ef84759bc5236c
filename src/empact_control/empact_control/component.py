"""The CVT component controller (§4.3): estimator, K1, K2, K3 with feedforward, scheduling, switching
and a measurement watchdog, closed in the sequential order K1 → K2 → K3.

This is the ROS-free core the batch runner uses; the three ROS nodes each wrap one of
:attr:`ComponentController.k1`, :attr:`k2`, :attr:`k3` with their own :class:`Watchdog` of the same
``watchdog_periods`` and ``watchdog_recover``, which a node also trips after ``stale_after_s`` of wall time
without a measurement (:mod:`empact_control.nodes.controller_node`).
"""

from __future__ import annotations

from typing import Any

from empact_control.config import ControllerConfig
from empact_control.controllers import RatioController, SlipController, VelocityController
from empact_control.estimator import Estimator
from empact_control.feedforward import ClampingFeedforward, TractionCurve
from empact_control.watchdog import Watchdog, diagnostic_text, part_status
from empact_msgs_py.types import (
    STAMP_NS_MAX,
    DiagnosticStatus,
    Measurement,
    PrimaryServoCommand,
    References,
    SecondaryServoCommand,
    unchecked,
)
from empact_plant.params import PlantParams

__all__ = ["ComponentController"]


class ComponentController:
    """K1 (ratio), K2 (secondary-servo velocity), K3 (slip + clamping feedforward) for one plant.

    ``update(meas, refs)`` answers the measurement stamped t_k with three commands stamped t_k.
    """

    def __init__(self, params: PlantParams, cfg: ControllerConfig | None = None, *,
                 mu: TractionCurve | None = None) -> None:
        self.params = params
        self.cfg = cfg if cfg is not None else ControllerConfig()
        self.estimator = Estimator(params)
        self.k1 = RatioController(params, self.cfg)
        ff = ClampingFeedforward(params, self.cfg, mu)  # one traction table for K2's floor and K3's
        self.k2 = VelocityController(params, self.cfg, self.estimator, feedforward=ff)
        self.k3 = SlipController(params, self.cfg, estimator=self.estimator, feedforward=ff)
        self.watchdog = Watchdog(period_ns=round(self.cfg.dt * 1e9), max_periods=self.cfg.watchdog_periods,
                                 recover=self.cfg.watchdog_recover)
        self._refs: References | None = None
        """The references the controllers hold (set_reference only reads them; messages are immutable)."""

    def reset(self) -> None:
        """All controllers and the watchdog back to their initial state."""
        self.k1.reset()
        self.k2.reset()
        self.k3.reset()
        self.watchdog.reset()
        self._refs = None

    def preset(self, T_mp: float, T_ms: float) -> None:
        """Start bumplessly from the torques that hold the plant (e.g. ``Plant.settle``'s hold command):
        K1's integrator holds T_mp, K3 switches on from T_ms."""
        self.k1.preset(T_mp)
        self.k3.preset(T_ms)

    def update(self, meas: Measurement, refs: References, now_ns: int | None = None
               ) -> tuple[PrimaryServoCommand, SecondaryServoCommand, SecondaryServoCommand]:
        """(K1 → T_mp, K2 → T_ms part, K3 → T_ms part incl. feedforward), stamped with the measurement's stamp."""
        stamp = meas.stamp_ns
        t = stamp * 1e-9
        ok = self.watchdog.observe(stamp, now_ns)
        if ok:
            if refs is not self._refs:  # held references (the source's rate) are set once
                for k in (self.k1, self.k2, self.k3):
                    k.set_reference(refs)
                self._refs = refs
            u1 = self.k1.update(t, meas)
            u2 = self.k2.update(t, meas)
            u3 = self.k3.update(t, meas)
            self.k2.set_clamping_command(u3)  # used in the next sample (as over the topic)
        else:
            u1, u2, u3 = self.k1.safe(t), self.k2.safe(t), self.k3.safe(t)
        total = u1 + u2 + u3
        if type(stamp) is int and 0 <= stamp < STAMP_NS_MAX and type(total) is float and total - total == 0.0:
            # what the constructors' checks accept (an integer stamp in range, finite torques): skip them
            return (unchecked(PrimaryServoCommand, stamp, (u1,)), unchecked(SecondaryServoCommand, stamp, (u2,)),
                    unchecked(SecondaryServoCommand, stamp, (u3,)))
        return (PrimaryServoCommand(stamp_ns=stamp, T=u1), SecondaryServoCommand(stamp_ns=stamp, T=u2),
                SecondaryServoCommand(stamp_ns=stamp, T=u3))

    def tick(self, now_ns: int) -> tuple[float, float, float] | None:
        """Timer tick with no new measurement: the safe torques if the watchdog trips, else ``None``."""
        if self.watchdog.check(now_ns):
            return None
        t = now_ns * 1e-9
        return self.k1.safe(t), self.k2.safe(t), self.k3.safe(t)

    def snapshot(self) -> dict[str, Any]:
        """State of every part (for logs and /diagnostics)."""
        return {"k1": self.k1.snapshot(), "k2": self.k2.snapshot(), "k3": self.k3.snapshot(),
                "watchdog": {"tripped": self.watchdog.tripped, "reason": self.watchdog.reason,
                             "trips": self.watchdog.trips}}

    def diagnostics(self) -> list[DiagnosticStatus]:
        """One /diagnostics status per controller: level, mode/reason and named values."""
        out = []
        wd = self.watchdog
        for k in (self.k1, self.k2, self.k3):
            snap = k.snapshot()
            level, msg = part_status(snap, wd)
            values = {key: diagnostic_text(v) for key, v in snap.items()}
            out.append(DiagnosticStatus(name=k.name, level=level, message=msg, values=values))
        return out
