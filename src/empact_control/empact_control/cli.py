"""``empact control ...``: loop analysis and tuning of K1, K2, K3 on the linearized rig (§4.3, §6.1–6.2)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import yaml

from empact_control.config import SCHEDULE_ROWS, ControllerConfig
from empact_control.errors import ConfigError, OptionError
from empact_control.loops import LOOP_TARGETS_HZ, RATIOS, figures_of, open_loops, plot_loops, tune
from empact_msgs_py.strict_json import dumps as json_dumps
from empact_plant.params import load_params, params_problem

__all__ = ["register"]

_PLOT_FORMATS = ("png", "pdf", "svg")


def _config(args: argparse.Namespace) -> ControllerConfig:
    """The ``--controller`` file's parameters (defaults without one); errors name the flag and the file."""
    if not args.controller:
        return ControllerConfig()
    try:
        return ControllerConfig.from_yaml(args.controller)
    except ConfigError as exc:
        if exc.name == "config" and exc.value == str(args.controller):  # about the file itself
            raise OptionError("--controller", args.controller, exc.problem) from None
        raise OptionError("--controller", args.controller, f"{exc.name} = {exc.value!r}: {exc.problem}") from None


def _params(args: argparse.Namespace) -> Any:
    """The ``--config`` plant parameter set; errors name the flag and the set."""
    try:
        return load_params(args.config)
    except (TypeError, ValueError) as exc:  # the plant's ParameterError is a ValueError
        raise OptionError("--config", args.config, params_problem(exc)) from None


def _ratios(args: argparse.Namespace, params: Any) -> list[float]:
    """The ``--ratios``, each finite and within the plant's ratio range r_g,min..r_g,max [-]."""
    g = params.geometry
    for r in args.ratios:
        if not (math.isfinite(r) and g.r_g_min <= r <= g.r_g_max):
            raise OptionError("--ratios", r, f"must be a ratio r_g within {g.r_g_min:g}..{g.r_g_max:g} "
                              f"(the end stops of {args.config})")
    return list(args.ratios)


def _cmd_loops(args: argparse.Namespace) -> int:
    params, cfg = _params(args), _config(args)
    plot = _plot_path(args.plot) if args.plot else None
    ratios = ({f"r_g={r:g}": r for r in _ratios(args, params)} if getattr(args, "ratios", None) else dict(RATIOS))
    loops = {name: open_loops(params, cfg, r) for name, r in ratios.items()}
    result: dict[str, Any] = {name: figures_of(lp, cfg) for name, lp in loops.items()}
    if plot is not None:
        plot_loops(loops, result, plot)
    if args.json:
        print(json_dumps(result))
        return 0
    for ratio, figs in result.items():
        print(f"{ratio} (r_g = {figs['r_g']}, ν = {figs['nu'] * 100:.2f} %, g_K3 = {figs['g_K3']:.3g}):")
        for loop in ("ratio", "velocity", "slip"):
            f = figs[loop]
            crossings = ", ".join(f"{c:.2f}" for c in f["crossings_hz"])
            print(f"  {loop:8s} bandwidth {_num(f['bandwidth_hz'], 6, 2)} Hz   PM {_num(f['phase_margin_deg'], 5, 1)} °"
                  f"   GM {_num(f['gain_margin_db'], 5, 1)} dB   stable {f['stable']}"
                  + (f"   (0 dB at {crossings} Hz)" if len(f["crossings_hz"]) > 1 else ""))
        print(f"  K1 alone stable: {figs['stable_K1']}; K1+K2 (K3 off) stable: {figs['stable_K1_K2']}")
    if plot is not None:
        print(f"Bode plot of the open loops: {plot}")
    return 0


def _num(value: float, width: int, prec: int) -> str:
    """``value`` in ``width`` characters with ``prec`` decimals, "none" for an undefined figure (NaN / ∞)."""
    return f"{value:{width}.{prec}f}" if math.isfinite(value) else f"{'none':>{width}}"


def _plot_path(value: str) -> Path:
    """The ``--plot`` file: a suffix matplotlib writes and an existing directory."""
    path = Path(value)
    if path.suffix.lower().lstrip(".") not in _PLOT_FORMATS:
        raise OptionError("--plot", value, f"must end in one of {', '.join('.' + s for s in _PLOT_FORMATS)}")
    if not path.parent.is_dir():
        raise OptionError("--plot", value, f"directory {path.parent} does not exist")
    return path


def _cmd_tune(args: argparse.Namespace) -> int:
    f_lo, f_hi = LOOP_TARGETS_HZ["ratio"]
    window: list[str] = []

    def report(lo: float, hi: float) -> None:
        band = f"LOW, MED and OD within {f_lo:g}–{f_hi:g} Hz"
        window.append(f"K1: gains {lo:.5g}–{hi:.5g} N·m/rad put {band}; the centre is used" if lo <= hi else
                      f"K1: no single gain puts {band} (the band's low end needs ≥ {lo:.5g}, its high end "
                      f"allows ≤ {hi:.5g} N·m/rad); the centre splits the miss")

    cfg = tune(_params(args), _config(args), on_k1_window=report)
    keys = ("k1_gain", "k2_gain", "k3_gain", "schedule_slip", *SCHEDULE_ROWS)
    out = {k: v for k, v in cfg.to_mapping().items() if k in keys}
    print(json_dumps(out) if args.json else yaml.safe_dump(out, sort_keys=False), end="")
    for line in window:
        print(line, file=sys.stderr)
    return 0


def register(subparsers: Any) -> None:
    """Add ``control loops [--config C] [--controller F] [--json]`` and ``control tune``."""
    p = subparsers.add_parser("control", help="CVT component controller: loop analysis and tuning")
    sub = p.add_subparsers(dest="control_command", required=True)
    for name, func, text in (("loops", _cmd_loops, "bandwidths, margins, stability of K1, K2, K3 at LOW/MED/OD"),
                             ("tune", _cmd_tune, "gains for the target crossovers and the g_K3 schedule")):
        q = sub.add_parser(name, help=text)
        q.add_argument("--config", default="rig-p2", help="plant parameter set (default rig-p2)")
        q.add_argument("--controller", help="controller parameter YAML (default: built-in defaults)")
        q.add_argument("--json", action="store_true", help="JSON on stdout")
        if name == "loops":
            q.add_argument("--ratios", type=float, nargs="+", metavar="R_G",
                           help="analyse at these ratios instead of LOW/MED/OD, each at its slip reference (1.8 %% at "
                           "0.5, 0.8 %% from 1 to 2): checks the g_K3 schedule between its rows")
            q.add_argument("--plot", metavar="FILE", help="also write a Bode plot of the three open loops at each "
                           "ratio (.png, .pdf or .svg), target crossover bands shaded")
        q.set_defaults(func=func)
