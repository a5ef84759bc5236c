"""The ``empact`` command: one entry point for every tool of the workspace.

Each package contributes its subcommands through a ``register(subparsers)`` function; a package
whose module is not there (or not importable) contributes nothing, so ``--help`` lists only what works.
Errors of the project's packages become one line on stderr and exit code 2; anything else is a bug and
keeps its traceback. A reader that closes stdout early (``empact analyze BAG --json | head``) ends the
command quietly with exit code 141, as a tool stopped by SIGPIPE.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

__all__ = ["build_parser", "main"]

# The modules that may contribute subcommands, in --help order: the workspace's own (one per command
# group, in this package) and the other packages' CLIs.
_CONTRIBUTORS = (
    "empact_ws.cli.run",
    "empact_ws.cli.batch",
    "empact_ws.cli.analyze",
    "empact_ws.cli.reproduce",
    "empact_ws.cli.replay",
    "empact_plant.cli",
    "empact_control.cli",
    "empact_control.ident.cli",
    "empact_strategy.cli",
)


def _project_errors() -> tuple[type[BaseException], ...]:
    errors: list[type[BaseException]] = []
    for module, name in (
        ("empact_msgs_py.errors", "ContractError"),
        ("empact_plant.errors", "PlantError"),
        ("empact_control.errors", "ControlError"),
        ("empact_control.ident.errors", "IdentError"),
        ("empact_strategy.errors", "StrategyError"),
        ("empact_ws.errors", "EmpactError"),
    ):
        try:
            errors.append(getattr(importlib.import_module(module), name))
        except (ImportError, AttributeError):
            continue
    return tuple(errors)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every available contributor registered."""
    parser = argparse.ArgumentParser(
        prog="empact",
        description="Empact CVT control stack: simulate the rig, run experiments and drive cycles, "
        "analyse bags, identify and design controllers.",
        epilog="Run 'empact <command> --help' for a command's options.",
    )
    sub = parser.add_subparsers(dest="command", metavar="<command>")
    for module in _CONTRIBUTORS:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name and module.startswith(exc.name):
                continue  # that part of the workspace is not built yet
            raise
        register = getattr(mod, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``empact`` with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        code = int(func(args) or 0)
        sys.stdout.flush()  # a closed pipe surfaces here, not at exit
        return code
    except BrokenPipeError:
        return _stdout_gone()
    except KeyboardInterrupt:
        print("empact: interrupted", file=sys.stderr)
        return 130
    except _project_errors() as exc:
        print(f"empact {args.command}: {exc}", file=sys.stderr)
        return 2


_SIGPIPE_EXIT = 128 + 13
"""Exit code of a command whose stdout reader went away (``... | head``): what a shell shows for SIGPIPE."""


def _stdout_gone() -> int:
    """The reader of stdout closed the pipe: point stdout at /dev/null, so that the interpreter's final flush
    does not fail again, and end quietly (Python's documented recipe for SIGPIPE)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # stdout is no file (captured): nothing is left to flush into the pipe
        pass
    return _SIGPIPE_EXIT

