"""The impulse-versus-step reconstruction example of thesis §5.2 (Figures 5.2–5.4).

System: H(s) = k ω_n² / (s² + 2ζω_n s + ω_n²) with ω_n = 100 rad/s (f_n = 100/2π Hz), ζ = 0.25 and
low-frequency gain k = −20 dB = 0.1; a unit pulse of 0.01 s (l = 10 samples) at 1 kHz; white Gaussian
noise of standard deviation ``noise_std`` added to the output (the thesis says only "random noise";
the default 2e-5 — 0.04 % of the 0.049 pulse-response peak — is assumed, see ``DEFAULT_NOISE_STD``).
Order ρ = 2 by default: the thesis reads two dominant modes off both singular-value plots (Fig. 5.3).
The pulse response is simulated exactly (ZOH discretization of H at 1 kHz); the errors |H − Ĥ| are
taken against that ZOH-discretized H, the best a sampled-data realization can reach.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
from numpy.typing import NDArray

from empact_control.ident.errors import DataError
from empact_control.ident.realization import (
    Method,
    Realization,
    impulse_from_pulse,
    modal_parameters,
    realize,
    step_from_pulse,
)

__all__ = [
    "DEFAULT_NOISE_STD",
    "EnsembleResult",
    "ExampleResult",
    "ReconstructionSummary",
    "example_system",
    "plot_example",
    "run_ensemble",
    "run_example",
]

Array = NDArray[np.float64]

#: Output noise std [-] of the §5.2 example (assumed: the thesis gives no level). At 2e-5 with a
#: 0.3 s record the ensemble over seeds shows Figure 5.4's split (step better near DC, impulse better
#: around and above the resonance); at ≥ 5e-5 with 0.6 s records the step reconstruction wins at all
#: frequencies, and the impulse one's singular-value gap closes (Fig. 5.3's warning).
DEFAULT_NOISE_STD = 2e-5
OMEGA_N = 100.0  # ω_n [rad/s], §5.2
ZETA = 0.25  # ζ [-], §5.2
GAIN = 0.1  # low-frequency gain, −20 dB, §5.2
DT = 1e-3  # 1000 Hz sampling, §5.2
PULSE_LENGTH = 10  # l = 0.01 s, §5.2
SPLIT_HZ = 10.0  # the low/high frequency split of the summary


def example_system() -> control.TransferFunction:
    """The continuous second-order system H(s) of §5.2."""
    return control.tf([GAIN * OMEGA_N**2], [1.0, 2.0 * ZETA * OMEGA_N, OMEGA_N**2])


@dataclass(frozen=True)
class ReconstructionSummary:
    """Per reconstruction: identified f_n [Hz], ζ [-], DC gain [dB], max |H − Ĥ| below/above 10 Hz.

    ``err_dc`` is |H(1) − Ĥ(1)|, the error at zero frequency.
    """

    method: str
    order: int
    f_n_hz: float
    zeta: float
    dc_gain_db: float
    max_err_below_10hz: float
    max_err_above_10hz: float
    err_dc: float

    def as_dict(self) -> dict[str, float | int | str]:
        """JSON-ready mapping (keys as in the CLI contract)."""
        return {
            "method": self.method,
            "order": self.order,
            "f_n_hz": self.f_n_hz,
            "zeta": self.zeta,
            "dc_gain_db": self.dc_gain_db,
            "max_err_below_10hz": self.max_err_below_10hz,
            "max_err_above_10hz": self.max_err_above_10hz,
            "err_dc": self.err_dc,
        }


@dataclass(frozen=True)
class ExampleResult:
    """Everything Figures 5.2–5.4 show, plus the summaries."""

    t: Array
    pulse_response: Array
    impulse: Array
    step: Array
    f_hz: Array
    error: dict[str, Array]
    realizations: dict[str, Realization]
    summaries: dict[str, ReconstructionSummary]
    noise_std: float
    seed: int


def run_example(
    *,
    noise_std: float = DEFAULT_NOISE_STD,
    seed: int = 0,
    n_samples: int = 300,
    hankel_size: int | None = None,
    order: int | None = 2,
) -> ExampleResult:
    """Simulate the noisy pulse response and identify it with both reconstructions.

    ``order=None`` selects ρ from the largest gap of the Hankel singular values (ρ ≤ 10);
    ``hankel_size=None`` uses r = floor((N−1)/2) as the thesis (r = floor(N/2)).
    """
    if noise_std < 0.0:
        raise DataError("noise_std", noise_std, "must be >= 0")
    if n_samples < 4 * PULSE_LENGTH:
        raise DataError("n_samples", n_samples, f"must be >= {4 * PULSE_LENGTH}")
    h_c = example_system()
    h_d = control.sample_system(h_c, DT, method="zoh")
    t = np.arange(n_samples, dtype=float) * DT
    u = np.zeros(n_samples)
    u[:PULSE_LENGTH] = 1.0
    y = np.asarray(control.forced_response(h_d, T=t, U=u).outputs, dtype=float)
    rng = np.random.default_rng(seed)
    y_noisy = y + noise_std * rng.standard_normal(n_samples)
    f = np.logspace(-1.0, np.log10(0.5 / DT * 0.999), 400)
    h_true = np.asarray(h_d(np.exp(1j * 2.0 * np.pi * f * DT)), dtype=complex).reshape(-1)
    realizations: dict[str, Realization] = {}
    errors: dict[str, Array] = {}
    summaries: dict[str, ReconstructionSummary] = {}
    methods: tuple[Method, ...] = ("impulse", "step")
    for m in methods:
        rz = realize(
            y_noisy, pulse_length=PULSE_LENGTH, dt=DT, method=m, order=order,
            hankel_size=hankel_size, max_order=10,
        )
        err = np.abs(rz.frequency_response(f)[:, 0, 0] - h_true)
        modes = [md for md in modal_parameters(rz.A, DT) if md.zeta < 1.0]
        dominant = min(modes, key=lambda md: abs(md.f_n_hz - OMEGA_N / (2 * np.pi))) if modes else None
        dc_c = complex(rz.frequency_response(np.array([0.0]))[0, 0, 0])
        dc = abs(dc_c)
        realizations[m], errors[m] = rz, err
        summaries[m] = ReconstructionSummary(
            method=m,
            order=rz.order,
            f_n_hz=float(dominant.f_n_hz) if dominant else float("nan"),
            zeta=float(dominant.zeta) if dominant else float("nan"),
            dc_gain_db=float(20.0 * np.log10(dc)) if dc > 0 else float("-inf"),
            max_err_below_10hz=float(err[f < SPLIT_HZ].max()),
            max_err_above_10hz=float(err[f >= SPLIT_HZ].max()),
            err_dc=float(abs(dc_c - GAIN)),
        )
    return ExampleResult(
        t=t,
        pulse_response=y_noisy,
        impulse=impulse_from_pulse(y_noisy, pulse_length=PULSE_LENGTH)[:, 0, 0],
        step=step_from_pulse(y_noisy, pulse_length=PULSE_LENGTH)[:, 0, 0],
        f_hz=f,
        error=errors,
        realizations=realizations,
        summaries=summaries,
        noise_std=noise_std,
        seed=seed,
    )


@dataclass(frozen=True)
class EnsembleResult:
    """Figure 5.4 over ``n_seeds`` noise seeds: median error curves and how often each method wins.

    ``step_wins_low``: fraction of seeds whose step error, averaged below ``LOW_HZ``, is the lower;
    ``impulse_wins_resonance``: fraction whose impulse error averaged over 10–30 Hz is the lower.
    """

    f_hz: Array
    median_error: dict[str, Array]
    step_wins_low: float
    impulse_wins_resonance: float
    n_seeds: int
    noise_std: float

    def as_dict(self) -> dict[str, float | int]:
        """JSON-ready summary (band means of the median curves and the win fractions)."""
        f = self.f_hz
        low, band = f < LOW_HZ, (f >= SPLIT_HZ) & (f < 30.0)
        return {
            "n_seeds": self.n_seeds,
            "noise_std": self.noise_std,
            "median_err_below_2hz_impulse": float(np.mean(self.median_error["impulse"][low])),
            "median_err_below_2hz_step": float(np.mean(self.median_error["step"][low])),
            "median_err_10_30hz_impulse": float(np.mean(self.median_error["impulse"][band])),
            "median_err_10_30hz_step": float(np.mean(self.median_error["step"][band])),
            "step_wins_below_2hz": self.step_wins_low,
            "impulse_wins_10_30hz": self.impulse_wins_resonance,
        }


LOW_HZ = 2.0  # the "low frequency" band of the ensemble statistic


def run_ensemble(
    *, n_seeds: int = 30, noise_std: float = DEFAULT_NOISE_STD, n_samples: int = 300, order: int | None = 2
) -> EnsembleResult:
    """:func:`run_example` for seeds 0 … n_seeds−1; Figure 5.4 as a statistic, not one noise draw."""
    if n_seeds < 1:
        raise DataError("n_seeds", n_seeds, "must be >= 1")
    runs = [run_example(noise_std=noise_std, seed=s, n_samples=n_samples, order=order) for s in range(n_seeds)]
    f = runs[0].f_hz
    err = {m: np.array([r.error[m] for r in runs]) for m in ("impulse", "step")}
    low, band = f < LOW_HZ, (f >= SPLIT_HZ) & (f < 30.0)
    return EnsembleResult(
        f_hz=f,
        median_error={m: np.median(e, axis=0) for m, e in err.items()},
        step_wins_low=float(np.mean(err["step"][:, low].mean(axis=1) < err["impulse"][:, low].mean(axis=1))),
        impulse_wins_resonance=float(
            np.mean(err["impulse"][:, band].mean(axis=1) < err["step"][:, band].mean(axis=1))
        ),
        n_seeds=n_seeds,
        noise_std=noise_std,
    )


def plot_example(result: ExampleResult, out_dir: Path, ensemble: EnsembleResult | None = None) -> Path:
    """Figures 5.2–5.4 as three panels in ``out_dir/ident_example.png``; returns the path."""
    import matplotlib  # noqa: PLC0415 — matplotlib is optional: only the figure needs it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415 — matplotlib is optional: only the figure needs it

    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    ax[0].plot(result.t, result.pulse_response, "--", label="pulse response")
    ax[0].plot(result.t, result.impulse, "-", label="impulse reconstruction")
    ax[0].plot(result.t, result.step, "-.", label="step reconstruction")
    ax[0].set(xlabel="t [s]", ylabel="y [-]", title="Fig. 5.2: pulse response and reconstructions")
    ax[0].legend()
    n_sv = 20
    ax[1].semilogy(result.realizations["impulse"].singular_values[:n_sv], "x", label="impulse")
    ax[1].semilogy(result.realizations["step"].singular_values[:n_sv], "o", mfc="none", label="step")
    ax[1].set(xlabel="index", ylabel="σ", title="Fig. 5.3: Hankel singular values")
    ax[1].legend()
    ax[2].loglog(result.f_hz, result.error["impulse"], "-", label="impulse")
    ax[2].loglog(result.f_hz, result.error["step"], "-.", label="step")
    if ensemble is not None:
        ax[2].loglog(ensemble.f_hz, ensemble.median_error["impulse"], "-", color="C0", lw=2.5, alpha=0.4,
                     label=f"impulse, median of {ensemble.n_seeds} seeds")
        ax[2].loglog(ensemble.f_hz, ensemble.median_error["step"], "-.", color="C1", lw=2.5, alpha=0.4,
                     label=f"step, median of {ensemble.n_seeds} seeds")
    ax[2].axvline(SPLIT_HZ, color="0.7", lw=0.8)
    ax[2].set(xlabel="f [Hz]", ylabel="|H − Ĥ|", title="Fig. 5.4: estimation error")
    ax[2].legend()
    fig.suptitle(f"§5.2 example, output noise σ = {result.noise_std:g}, seed {result.seed}")
    fig.tight_layout()
    path = out_dir / "ident_example.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
