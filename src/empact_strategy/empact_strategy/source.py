"""DriveCycleSource: strategy + driver of a drive cycle as a :class:`empact_msgs_py.protocols.Source`.

The composition of the two cores that the graph runs as the ``driver`` and ``strategy`` nodes, in the
order the nodes answer: at each due sample k (every 1/rate_hz, 100 Hz by default, from the first
measurement on)

1. :class:`~empact_strategy.driver_core.DriverCore` answers from measurement k and the strategy's
   references of the previous sample (its driver PI / pedal script, idle guard, brake, load motor /
   vehicle emulation) → :class:`MotorCommand`, :class:`DriverSignals`;
2. :class:`~empact_strategy.strategy_core.StrategyCore` answers from measurement k and the driver's
   signals of sample k (TC lock-up, shift modes, variogram, pulley-speed reference, T_p estimate,
   slip reference) → :class:`References`, :class:`TcCommand`.

Only the :class:`Measurement` is read (ground truth is not used). The cores exchange the very messages
the nodes exchange over ``/empact/driver`` and ``/empact/references`` (a carrier round trip is exact),
so this source gives, bit for bit, what the two nodes give. One consequence of the order: the driver's
torque split uses the r_g,ref *and the TC state* of the strategy's previous sample (the TC state of the
current one before the two were split); a lock-up at sample k reaches the split at k + 1.
"""

from __future__ import annotations

from typing import Any

from empact_msgs_py.protocols import SourceOutput
from empact_msgs_py.types import GroundTruth, Measurement, References
from empact_strategy.config import CYCLES, CycleConfig
from empact_strategy.driver_core import DriverCore
from empact_strategy.strategy_core import StrategyCore

__all__ = ["CYCLES", "DriveCycleSource"]


class DriveCycleSource:
    """Strategy and driver of a drive cycle (see the module docstring)."""

    def __init__(self, params: Any, *, cycle: str = "ftp72", rate_hz: float = 100.0, od_limit: float | None = None,
                 speed_signal: str = "load", duration_s: float | None = None,
                 sections: dict[str, Any] | None = None, config: CycleConfig | None = None) -> None:
        """``params`` is the plant's :class:`empact_plant.params.PlantParams`; a parsed ``config``
        (:class:`~empact_strategy.config.CycleConfig`) replaces the other keyword arguments."""
        self._output = SourceOutput
        self.config = config if config is not None else CycleConfig.build(
            params, cycle=cycle, rate_hz=rate_hz, od_limit=od_limit, speed_signal=speed_signal,
            duration_s=duration_s, sections=sections)
        self.params = params
        self.driver_core = DriverCore(params, self.config)
        self.strategy_core = StrategyCore(params, self.config)
        self.cycle = self.config.cycle
        self.rate_hz = self.config.rate_hz
        self.dt = self.config.dt
        self.speed_signal = self.config.speed_signal
        self._period_ns = self.config.period_ns
        self.duration = self.driver_core.duration
        # the parts, for tests and figures
        self.road = self.driver_core.road
        self.driveline = self.driver_core.driveline
        self.engine = self.driver_core.engine
        self.driver = self.driver_core.driver
        self.trace = self.driver_core.trace
        self.script = self.driver_core.script
        self.variogram = self.strategy_core.variogram
        self.reference = self.strategy_core.reference
        self.shift_mode = self.strategy_core.shift_mode
        self.slip = self.strategy_core.slip
        self.tc = self.strategy_core.tc
        self.reset()

    @classmethod
    def from_config(cls, params: Any, cfg: dict[str, Any]) -> DriveCycleSource:
        """Build from a scenario's ``source:`` mapping ({kind: drive-cycle, cycle: ftp72|audi-a3, ...})."""
        return cls(params, config=CycleConfig.from_config(params, cfg))

    def reset(self) -> None:
        """Back to t = 0 (the first update initializes the filters from its measurement)."""
        self._started = False
        self._next_due_ns = 0
        self.driver_core.reset()
        self.strategy_core.reset()
        self._references: References | None = None

    def done(self, stamp_ns: int) -> bool:
        """The cycle is over at ``stamp_ns``."""
        return self.driver_core.done(stamp_ns)

    def update(self, measurement: Measurement, truth: GroundTruth | None) -> SourceOutput:
        """Answer the measurement stamped t_k (``truth`` is not used).

        Due every 1/rate_hz from the first measurement on; called in between (e.g. by a 1 kHz loop) it
        answers an empty :class:`SourceOutput`, i.e. "keep the last values".
        """
        m = measurement
        if not self._started:
            self._started = True
            self._next_due_ns = m.stamp_ns
        if m.stamp_ns < self._next_due_ns:
            return self._output()  # not due: the last answer holds (protocols.py timing rule)
        self._next_due_ns += self._period_ns
        drv = self.driver_core.update(m, self._references)
        strat = self.strategy_core.update(m, drv.signals)
        self._references = strat.references
        return self._output(references=strat.references, motor=drv.motor, tc=strat.tc, driver=drv.signals)
