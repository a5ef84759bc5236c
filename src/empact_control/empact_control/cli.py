"""``empact control ...``: loop analysis and tuning of K1, K2, K3 on the linearized rig (§4.3, §6.1–6.2)."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from empact_control.config import SCHEDULE_ROWS, ControllerConfig
from empact_control.errors import ConfigError

__all__ = ["register"]


def _config(args: argparse.Namespace) -> ControllerConfig:
    return ControllerConfig.from_yaml(args.controller) if args.controller else ControllerConfig()


def _params(args: argparse.Namespace) -> Any:
    from empact_plant.params import load_params

    try:
        return load_params(args.config)
    except ValueError as exc:
        raise ConfigError("config", args.config, str(exc)) from None


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    return obj


def _cmd_loops(args: argparse.Namespace) -> int:
    from empact_control.loops import analyse, loop_figures

    ratios = getattr(args, "ratios", None)
    if ratios:
        params, cfg = _params(args), _config(args)
        result = _clean({f"r_g={r:g}": loop_figures(params, cfg, r) for r in ratios})
    else:
        result = _clean(analyse(_params(args), _config(args)))
    if args.json:
        print(json.dumps(result, indent=2))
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
