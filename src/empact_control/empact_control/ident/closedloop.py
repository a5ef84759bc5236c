"""Closed-loop identification of S and PS and the plant P = PS·S⁻¹, thesis §5.3 (eq. 5.21–5.22).

Pulses p_i are added to the controller outputs (Figure 5.5): u = p − K y, y = P u, so the maps from p
to the plant input u and output y are the (input) sensitivity S = (I + KP)⁻¹ and the process
sensitivity PS. Stacking u over y (eq. 5.21) gives one realization H = [S; PS] (eq. 5.22), and with
H = (A, B, [C_u; C_y], [D_u; D_y]) the plant follows exactly, at the order of H:

    P = PS·S⁻¹ = (A − B D_u⁻¹ C_u,  B D_u⁻¹,  C_y − D_y D_u⁻¹ C_u,  D_y D_u⁻¹)

(from p = D_u⁻¹(u − C_u x)); frequency-wise P(e^{jωT}) = PS·S⁻¹ pointwise.

The three identification steps of §5.3 are run by :func:`identify` against a *pulse-experiment
runner*: any callable ``runner(op, input_index, pulse_length, amplitude, repetitions) -> PulseRecord``
(the batch runner, the ROS graph or a simulation), one runner per step (which loops are closed is the
runner's business; :data:`IDENTIFICATION_STEPS` says which and what the outputs are).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from empact_control.ident.errors import DataError
from empact_control.ident.pretreat import PretreatConfig, pretreat
from empact_control.ident.realization import Method, Realization, realize

__all__ = [
    "IDENTIFICATION_STEPS",
    "ClosedLoopModel",
    "IdentStep",
    "PulseRecord",
    "PulseRunner",
    "identify",
    "identify_operating_point",
    "plant_frequency_response",
    "plant_from_closed_loop",
    "stack_pulse_responses",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class PulseRecord:
    """Repeated responses to one pulse experiment.

    ``responses`` (R, N, n_out): deviations from the operating point of the stacked signals
    [u_1 … u_nu, y_1 … y_ny] (eq. 5.21), the pulse starting at sample ``n_pre``; ``dt`` [s].
    """

    responses: Array
    dt: float
    pulse_length: int
    amplitude: float
    n_pre: int = 0
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        r = np.asarray(self.responses)
        if r.ndim != 3:
            raise DataError("PulseRecord.responses", r.shape, "expected (R, N, n_out)")
        if self.dt <= 0.0:
            raise DataError("PulseRecord.dt", self.dt, "must be > 0")
        if self.pulse_length < 1:
            raise DataError("PulseRecord.pulse_length", self.pulse_length, "must be >= 1")
        if self.amplitude == 0.0:
            raise DataError("PulseRecord.amplitude", self.amplitude, "must be non-zero")
        if not 0 <= self.n_pre < r.shape[1]:
            raise DataError("PulseRecord.n_pre", self.n_pre, f"must be in [0, {r.shape[1]})")


class PulseRunner(Protocol):
    """Runs ``repetitions`` pulse experiments at ``op`` on input ``input_index`` (p1 = 0, p2 = 1)."""

    def __call__(
        self, op: Any, input_index: int, pulse_length: int, amplitude: float, repetitions: int
    ) -> PulseRecord: ...


@dataclass(frozen=True)
class IdentStep:
    """One identification step of §5.3: closed loops and the stacked outputs ỹ_1…ỹ_4."""

    name: str
    closed_loops: tuple[str, ...]
    outputs: tuple[str, ...]
    description: str


IDENTIFICATION_STEPS: tuple[IdentStep, ...] = (
    IdentStep("step1", ("K1",), ("T_mp", "T_ms", "theta_mp", "omega_ms"),
              "K1 closed, K2 = K3 = 0: plant P from [T_mp, T_ms] to [θ_mp, ω_ms], to design K2"),
    IdentStep("step2", ("K1", "K2"), ("T_mp", "T_ms", "theta_mp", "nu"),
              "K1, K2 closed, K3 = 0: plant P_ω to the slip ν, to design a stabilizing K3"),
    IdentStep("step3", ("K1", "K2", "K3"), ("T_mp", "T_ms", "theta_mp", "nu"),
              "all loops closed: P_ω near the top of the traction curve, iterated over slip levels"),
)


def stack_pulse_responses(records: Sequence[Array]) -> Array:
    """Averaged responses per pulse input [(N, n_out), …] -> pulse-response matrix (N, n_out, n_in), eq. 5.21."""
    if not records:
        raise DataError("records", 0, "need at least one input's responses")
    arrs = [np.asarray(r, dtype=float) for r in records]
    n = min(a.shape[0] for a in arrs)
    if any(a.ndim != 2 or a.shape[1] != arrs[0].shape[1] for a in arrs):
        raise DataError("records", [a.shape for a in arrs], "expected equal (N, n_out) arrays")
    return np.stack([a[:n] for a in arrs], axis=-1)


def plant_from_closed_loop(
    h: Realization, *, n_u: int
) -> tuple[Array, Array, Array, Array]:
    """Plant P = PS·S⁻¹ as (A, B, C, D) from the stacked realization H = [S; PS] (eq. 5.22)."""
    if not 1 <= n_u < h.C.shape[0]:
        raise DataError("n_u", n_u, f"must be in [1, {h.C.shape[0]})")
    c_u, c_y = h.C[:n_u], h.C[n_u:]
    d_u, d_y = h.D[:n_u], h.D[n_u:]
    if d_u.shape[0] != d_u.shape[1]:
        raise DataError("S", d_u.shape, "needs as many pulse inputs as plant inputs")
    try:
        d_u_inv = np.linalg.inv(d_u)
    except np.linalg.LinAlgError as exc:
        raise DataError("D_u = S(∞)", d_u.tolist(), "is singular; S is not invertible") from exc
    a = h.A - h.B @ d_u_inv @ c_u
    return a, h.B @ d_u_inv, c_y - d_y @ d_u_inv @ c_u, d_y @ d_u_inv


def plant_frequency_response(s_f: CArray, ps_f: CArray) -> CArray:
    """Frequency-wise P = PS·S⁻¹ for (nf, nu, nu) S and (nf, ny, nu) PS."""
    return np.asarray(np.einsum("fij,fjk->fik", ps_f, np.linalg.inv(s_f)))


@dataclass(frozen=True)
class ClosedLoopModel:
    """Identified H = [S; PS] at one operating point, and P = PS·S⁻¹ (discrete, at H.dt)."""

    op: Any
    h: Realization
    n_u: int
    pulse_responses: Array
    plant: tuple[Array, Array, Array, Array] = field(repr=False)

    def responses(self, f_hz: Array) -> tuple[CArray, CArray, CArray]:
        """(S, PS, P) frequency responses at f [Hz]: shapes (nf, nu, nu), (nf, ny, nu), (nf, ny, nu)."""
        hf = self.h.frequency_response(f_hz)
        s_f, ps_f = hf[:, : self.n_u], hf[:, self.n_u :]
        a, b, c, d = self.plant
        z = np.exp(1j * 2.0 * np.pi * np.asarray(f_hz, dtype=float) * self.h.dt)
        eye = np.eye(a.shape[0])
        p_f = np.array([c @ np.linalg.solve(zk * eye - a, b) + d for zk in z], dtype=complex)
        return s_f.astype(complex), ps_f.astype(complex), p_f


def identify_operating_point(
    runner: PulseRunner,
    op: Any,
    *,
    n_u: int = 2,
    pulse_length: int = 10,
    amplitude: float | Sequence[float] = 1.0,
    repetitions: int = 10,
    pretreat_config: PretreatConfig | None = None,
    method: Method = "impulse",
    order: int | None = None,
    hankel_size: int | None = None,
    max_order: int | None = 30,
    threshold_db: float | None = None,
) -> ClosedLoopModel:
    """Pulse every input, pre-treat and average, stack (5.21), realize H (5.22), P = PS·S⁻¹.

    The default pre-treatment is outlier removal and averaging only: a zero-phase low-pass smears the
    pulse onset before sample ``n_pre`` and trend correction needs a decayed tail, so both are opt-in
    through ``pretreat_config`` (e.g. the 8th-order 25 Hz Butterworth of §5.4.2 for the noisy slip).
    """
    amps = [float(amplitude)] * n_u if isinstance(amplitude, int | float) else [float(a) for a in amplitude]
    if len(amps) != n_u:
        raise DataError("amplitude", amplitude, f"needs one amplitude per input ({n_u})")
    means: list[Array] = []
    dt = 0.0
    for i in range(n_u):
        rec = runner(op, i, pulse_length, amps[i], repetitions)
        cfg = pretreat_config or PretreatConfig(cutoff_hz=None, tail_fraction=None, n_pre=rec.n_pre)
        treated = pretreat(rec.responses, dt=rec.dt, config=cfg).mean
        means.append(treated[rec.n_pre :] / amps[i])
        dt = rec.dt
    pr = stack_pulse_responses(means)
    h = realize(
        pr, pulse_length=pulse_length, dt=dt, amplitude=1.0, method=method, order=order,
        hankel_size=hankel_size, max_order=max_order, threshold_db=threshold_db,
    )
    return ClosedLoopModel(op=op, h=h, n_u=n_u, pulse_responses=pr, plant=plant_from_closed_loop(h, n_u=n_u))


def identify(
    runners: Mapping[str, PulseRunner],
    operating_points: Sequence[Any],
    **kwargs: Any,
) -> dict[str, list[ClosedLoopModel]]:
    """The identification steps of §5.3 over several operating points.

    ``runners`` maps a step name of :data:`IDENTIFICATION_STEPS` ("step1", "step2", "step3") to the
    runner with those loops closed; steps run in that order (each one's controllers are designed
    from the previous step's models by the caller). ``kwargs`` go to :func:`identify_operating_point`.
    """
    known = [s.name for s in IDENTIFICATION_STEPS]
    unknown = sorted(set(runners) - set(known))
    if unknown:
        raise DataError("identification step", unknown, f"must be among {known}")
    return {
        name: [identify_operating_point(runners[name], op, **kwargs) for op in operating_points]
        for name in known
        if name in runners
    }
