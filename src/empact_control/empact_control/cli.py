"""``empact control ...``: loop analysis and tuning of K1, K2, K3 on the linearized rig (§4.3, §6.1–6.2)."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from empact_control.config import SCHEDULE_ROWS, ControllerConfig
from empact_control.errors import ConfigError, OptionError

__all__ = ["register"]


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
    from empact_plant.params import load_params, params_problem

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


def _clean(obj: Any) -> Any:
    """``obj`` for strict JSON: every non-finite float (an infinite gain margin: no crossing) as ``None``."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def _cmd_loops(args: argparse.Namespace) -> int:
    from empact_control.loops import analyse, loop_figures

    params, cfg = _params(args), _config(args)
    result: dict[str, Any]
    if getattr(args, "ratios", None):
        result = {f"r_g={r:g}": loop_figures(params, cfg, r) for r in _ratios(args, params)}
    else:
        result = analyse(params, cfg)
    if args.json:
        print(json.dumps(_clean(result), indent=2, allow_nan=False))
        return 0
    for ratio, figs in result.items():
        print(f"{ratio} (r_g = {figs['r_g']}, ν = {figs['nu'] * 100:.2f} %, g_K3 = {figs['g_K3']:.3g}):")
        for loop in ("ratio", "velocity", "slip"):
            f = figs[loop]
            bw = f["bandwidth_hz"] if f["bandwidth_hz"] is not None else float("nan")
            print(f"  {loop:8s} bandwidth {bw:6.2f} Hz   PM {f['phase_margin_deg']!s:>7.7} °"
                  f"   GM {f['gain_margin_db']!s:>7.7} dB   stable {f['stable']}")
        print(f"  K1 alone stable: {figs['stable_K1']}; K1+K2 (K3 off) stable: {figs['stable_K1_K2']}")
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    import yaml

    from empact_control.loops import tune

    cfg = tune(_params(args), _config(args))
    keys = ("k1_gain", "k2_gain", "k3_gain", "schedule_slip", *SCHEDULE_ROWS)
    out = {k: v for k, v in cfg.to_mapping().items() if k in keys}
    print(json.dumps(out, indent=2) if args.json else yaml.safe_dump(out, sort_keys=False), end="")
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
        q.set_defaults(func=func)
