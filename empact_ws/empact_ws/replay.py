"""``empact replay`` and ``empact compare``: play a bag back, re-run the closed loop on it, compare two runs (SPEC §7).

* :func:`play` republishes a bag's messages over DDS as recorded (raw CDR bytes, their recorded type
  and offered QoS), filtered by topic and remapped, paced at ``rate`` × the recorded rate (the log
  times are sim-time stamps) or, in lockstep, as fast as the subscribers acknowledge: after the
  messages of one stamp the player waits until every reliable subscriber has them (nothing is lost on
  the wire; a subscriber that does not keep up can still overflow its keep-last history of 1000).
* :func:`rerun` drives live plant and controllers (optionally with new controller parameters) with the
  bag's recorded source outputs — references, motor, TC and disturbance commands, driver signals —
  through a :class:`~empact_ws.bagsource.BagSource`, through the ROS graph or (``batch=True``) in the
  batch runner's loop, and records a new bag. The plant starts from the operating point of the
  scenario case named in the bag's custom data (``empact.scenario``, ``empact.case``,
  ``empact.config``, ``empact.seed``), settled by :func:`empact_ws.batch.prepare_case`, so an
  unchanged controller reproduces the recording message for message.
* :func:`compare` analyses two bags (:func:`empact_ws.analysis.analyze_bag`) and lists their figures
  side by side with absolute and relative differences, their message counts, and the largest
  difference of every common signal on the stamps both bags share.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from empact_msgs_py.runlog import Recorder, RunLog
from empact_msgs_py.strict_json import dumps as json_dumps
from empact_msgs_py.topics import (
    DIAGNOSTICS,
    GROUND_TRUTH,
    MEASUREMENT,
    RATIO_COMMAND,
    REFERENCES,
    SLIP_COMMAND,
    VELOCITY_COMMAND,
)
from empact_ws.errors import BagError, ConfigError

__all__ = ["PlayResult", "RerunResult", "compare", "format_comparison", "parse_remaps", "play", "register",
           "rerun", "rerun_batch"]


# --------------------------------------------------------------------------------------------------
# Playback


@dataclass(slots=True)
class PlayResult:
    """What :func:`play` published: messages per (remapped) topic, wall time, whether Ctrl-C stopped it."""

    published: dict[str, int]
    wall_s: float
    span_s: float
    interrupted: bool = False


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    """``["FROM:=TO", ...]`` → ``{FROM: TO}``; :class:`ConfigError` on a malformed item."""
    out: dict[str, str] = {}
    for item in items:
        src, sep, dst = item.partition(":=")
        if not sep or not src or not dst:
            raise ConfigError(f"--remap {item!r}: expected FROM:=TO, e.g. /empact/measurement:=/rig/measurement")
        out[src] = dst
    return out


def _selection(path: Path, topics: Sequence[str] | None, remap: Mapping[str, str]) -> tuple[Any, list[str]]:
    from empact_ws.bag import bag_info

    info = bag_info(path)
    present = sorted(info.topics)
    if not info.total_messages:
        raise BagError(f"bag {info.path}: nothing to replay: the bag has {len(present)} topic"
                       f"{'s' if len(present) != 1 else ''} but no messages")
    selected = list(dict.fromkeys(topics)) if topics else present
    for topic in selected:
        if topic not in info.topics:
            raise ConfigError(f"--topics {topic}: not a topic of bag {info.path}; its topics: {', '.join(present)}")
    for src in remap:
        if src not in selected:
            raise ConfigError(f"--remap {src}: not among the replayed topics of bag {info.path}")
    return info, selected


def _qos(conn: Any) -> Any:
    """The rclpy profile of the first QoS the recorded publisher offered (contract STREAM if none recorded)."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    from empact_msgs_py import ros
    from empact_msgs_py.topics import QosKind

    profiles = getattr(conn.ext, "offered_qos_profiles", None) or []
    if not profiles:
        return ros.qos_profile(QosKind.STREAM)
    q = profiles[0]

    def dur(t: Any) -> Duration:
        return Duration(seconds=int(t.sec), nanoseconds=int(t.nsec))

    kw: dict[str, Any] = {"history": HistoryPolicy(int(q.history.value)), "depth": max(int(q.depth), 1),
                          "reliability": ReliabilityPolicy(int(q.reliability.value)),
                          "durability": DurabilityPolicy(int(q.durability.value)),
                          "liveliness": LivelinessPolicy(int(q.liveliness.value))}
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = getattr(q, name)
        if t.sec or t.nsec:  # zero means "default" in a rosbag2 record
            kw[name] = dur(t)
    return QoSProfile(**kw)


def play(path: Path | str, *, topics: Sequence[str] | None = None, remap: Mapping[str, str] | None = None,
         rate: float = 1.0, lockstep: bool = False, domain_id: int | None = None, context: Any = None,
         wait_for_subscribers_s: float = 0.0, progress: bool = False) -> PlayResult:
    """Republish the bag at ``path`` (see the module docstring); returns what was published.

    Raises :class:`BagError` for a missing, unclosed or corrupt bag and :class:`ConfigError` for an
    unknown topic, a bad remap or rate — before anything is published.
    """
    import rclpy

    from empact_ws.bag import TYPESTORE
    from empact_ws.nodes.recorder_node import _message_class

    remap = dict(remap or {})
    if not lockstep and not (math.isfinite(rate) and rate > 0.0):
        raise ConfigError(f"--rate {rate!r}: must be a finite number > 0")
    info, selected = _selection(Path(path), topics, remap)
    own = context is None
    if own:
        import os

        context = rclpy.Context()
        rclpy.init(args=[], context=context, domain_id=domain_id if domain_id is not None else  # not sys.argv:
                   int(os.environ.get("ROS_DOMAIN_ID", "0")))  # its FROM:=TO would be read as ROS remap rules
    from rosbags.highlevel import AnyReader

    node = None
    reader = None
    published = {remap.get(t, t): 0 for t in selected}
    start = time.monotonic()
    span = (info.end_ns - info.start_ns) * 1e-9
    interrupted = False
    bar = None
    try:
        node = rclpy.create_node("player", context=context)
        reader = AnyReader([info.path], default_typestore=TYPESTORE)
        reader.open()
        conns = [c for c in reader.connections if c.topic in selected]
        pubs: dict[int, Any] = {}
        by_topic: dict[str, Any] = {}
        for c in conns:
            name = remap.get(c.topic, c.topic)
            if name not in by_topic:
                kind, qos = _message_class(c.msgtype), _qos(c)
                try:
                    by_topic[name] = node.create_publisher(kind, name, qos)
                except Exception as exc:  # rclpy InvalidTopicNameException and the like
                    raise ConfigError(f"--remap: cannot publish on {name!r}: {exc}") from None
            pubs[c.id] = by_topic[name]
        _wait_for_subscribers(list(by_topic.values()), wait_for_subscribers_s)
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=sum(info.topics[t][1] for t in selected), desc=f"replay {info.path.name}",
                       unit="msg", file=sys.stderr, mininterval=0.5)
        first: int | None = None
        pending: set[Any] = set()
        last_stamp = None
        try:
            for conn, stamp, raw in reader.messages(connections=conns):
                if first is None:
                    first = stamp
                if lockstep:
                    if stamp != last_stamp and pending:
                        _wait_acked(pending)
                        pending.clear()
                    last_stamp = stamp
                else:
                    delay = start + (stamp - first) * 1e-9 / rate - time.monotonic()
                    if delay > 0.0:
                        time.sleep(delay)
                pub = pubs[conn.id]
                pub.publish(bytes(raw))
                pending.add(pub)
                published[pub.topic_name] = published.get(pub.topic_name, 0) + 1
                if bar is not None:
                    bar.update(1)
            if lockstep and pending:
                _wait_acked(pending)
        except KeyboardInterrupt:
            interrupted = True
            print(f"empact replay: interrupted after {sum(published.values())} messages", file=sys.stderr)
        except (BagError, ConfigError):
            raise
        except Exception as exc:  # truncated chunk, CRC or zstd error inside the data section
            from empact_ws.bag import verify

            verify(info.path)  # names the damaged chunk, its topics and time span
            raise BagError(f"bag {info.path}: corrupt data: {type(exc).__name__}: {exc}") from None
    finally:
        if bar is not None:
            bar.close()
        if reader is not None:
            reader.close()
        if node is not None:
            node.destroy_node()
        if own:
            rclpy.try_shutdown(context=context)
    return PlayResult(published, time.monotonic() - start, span, interrupted)


def _wait_for_subscribers(pubs: list[Any], timeout_s: float) -> None:
    if timeout_s <= 0.0:
        return
    deadline = time.monotonic() + timeout_s
    while any(p.get_subscription_count() == 0 for p in pubs):
        if time.monotonic() > deadline:
            idle = sorted(p.topic_name for p in pubs if p.get_subscription_count() == 0)
            print(f"empact replay: no subscriber after {timeout_s:g} s on {', '.join(idle)}; playing anyway",
                  file=sys.stderr)
            return
        time.sleep(0.01)


def _wait_acked(pubs: set[Any]) -> None:
    from rclpy.duration import Duration

    for pub in pubs:
        if not pub.wait_for_all_acked(Duration(seconds=10)):
            raise BagError(f"replay: subscribers of {pub.topic_name} did not acknowledge within 10 s (lockstep)")


# --------------------------------------------------------------------------------------------------
# Re-run


@dataclass(slots=True)
class RerunResult:
    """A re-run: the new bag (if recorded), its RunLog (batch mode), the case it rebuilt, its figures."""

    bag: Path | None
    log: RunLog | None
    scenario: str
    case: str
    config: str
    seed: int
    samples: int
    controller: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0


def _controller_file(path: Path | str) -> dict[str, Any]:
    """Controller parameters of a YAML file (flat, or a ROS params file), validated by ControllerConfig."""
    from empact_control.config import ControllerConfig

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--controller-params {p}: no such file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        from empact_plant.params import yaml_problem

        raise ConfigError(f"--controller-params {p}: {yaml_problem(exc)}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"--controller-params {p}: must be a mapping of controller parameters")
    merged: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict) and "ros__parameters" in value:
            merged.update(value["ros__parameters"] or {})
        else:
            merged[str(key)] = value
    ControllerConfig.from_mapping(merged)  # unknown keys / bad values fail here, naming them
    return merged


def _rerun_case(path: Path, scenario: str | None, case: str | None, config: str | None, seed: int | None,
                controller: Mapping[str, Any] | None) -> tuple[dict[str, Any], dict[str, Any], str, int]:
    from empact_ws.bag import bag_info
    from empact_ws.batch import load_scenario

    custom = bag_info(path).custom_data
    name = scenario or custom.get("empact.scenario")
    if not name:
        raise BagError(f"bag {path}: its custom data names no scenario (empact.scenario), so the initial operating "
                       f"point is unknown; give --scenario")
    scen = load_scenario(name)
    cases = {c["name"]: c for c in scen["cases"]}
    case_name = case or custom.get("empact.case") or scen["cases"][0]["name"]
    if case_name not in cases:
        raise BagError(f"bag {path}: scenario {scen['name']} has no case {case_name!r}; cases: {sorted(cases)}")
    the_case = dict(cases[case_name])
    if controller:
        the_case["controller"] = {**(the_case.get("controller") or {}), **controller}
    cfg = config or custom.get("empact.config") or str(scen["config"])
    if seed is None:
        seed = int(custom.get("empact.seed", scen.get("seed") or 0))
    return scen, the_case, cfg, seed


def rerun(path: Path | str, *, out: Path | str | None = None, controller: Mapping[str, Any] | None = None,
          config: str | None = None, seed: int | None = None, scenario: str | None = None, case: str | None = None,
          batch: bool = False, progress: bool = True, domain_id: int | None = None) -> RerunResult:
    """Re-run the closed loop on the bag's recorded source outputs (see the module docstring).

    ``controller`` overrides controller parameters (ControllerConfig keys) over the recorded case's;
    ``scenario``/``case``/``config``/``seed`` override what the bag's custom data names. ``batch``
    runs the batch runner's loop without ROS (``out`` optional: the RunLog is returned either way);
    otherwise the in-process graph runs and records ``out`` (default ``bags/<name>_rerun_<time>``).
    """
    from empact_ws.bagsource import BagSource

    p = Path(path)
    if out is not None and Path(out).exists():
        raise ConfigError(f"bag {out}: already exists (choose another --bag or remove it)")
    scen, the_case, cfg, seed = _rerun_case(p, scenario, case, config, seed, controller)
    source = BagSource.from_bag(p)
    start = time.monotonic()
    overrides = dict(controller or {})
    if batch:
        from empact_plant.errors import PlantError
        from empact_plant.params import load_params
        from empact_ws.bag import write_runlog

        try:
            params = load_params(cfg)
        except PlantError as exc:
            raise ConfigError(f"config {cfg}: {exc}") from None
        log = rerun_batch(params, the_case, source, seed=seed, progress=progress)
        bag = None
        if out is not None:
            bag = Path(out)
            write_runlog(bag, log, custom_data={"empact.config": cfg, "empact.scenario": str(scen["name"]),
                                                "empact.case": str(the_case["name"]), "empact.seed": str(seed),
                                                "empact.rerun_of": str(p)})
        return RerunResult(bag, log, str(scen["name"]), str(the_case["name"]), cfg, seed, source.samples, overrides,
                           time.monotonic() - start)
    from empact_ws.graph import GraphOptions, run_graph

    if out is None:
        out = Path("bags") / f"{p.resolve().name}_rerun_{time.strftime('%Y%m%d_%H%M%S')}"
    result = run_graph(GraphOptions(scenario=str(scen["path"]), case=str(the_case["name"]), config=cfg, bag=Path(out),
                                    duration_s=source.duration, seed=seed, progress=progress, domain_id=domain_id,
                                    source=source, controller=overrides or None))
    samples = result.recorded.get(MEASUREMENT, source.samples)
    return RerunResult(result.bag, None, str(scen["name"]), str(the_case["name"]), cfg, seed, samples, overrides,
                       time.monotonic() - start)


def rerun_batch(params: Any, case: Mapping[str, Any], source: Any, *, seed: int = 0, progress: bool = False) -> RunLog:
    """The batch runner's lockstep loop (:func:`empact_ws.batch.run_case`, message for message) with ``source``
    in place of the case's own; the plant and controller are those of ``prepare_case(params, case)``."""
    from empact_msgs_py.lockstep import is_due, period_ns
    from empact_plant.model import PlantCommand
    from empact_ws.batch import prepare_case
    from empact_ws.sources import OUTPUT_TOPICS, SourceOutputs

    prep = prepare_case(params, case, seed=seed)
    plant, controller = prep.plant, prep.controller
    source.reset()
    src_period = period_ns(source.rate_hz, round(plant.dt * 1e9))
    outputs = SourceOutputs(source, tc_lock_initial=bool(prep.initial.get("tc_locked", True)))
    rec = Recorder()  # the batch runner's RunLog columns, as run_case keeps them
    meas, truth = plant.measure()
    last: dict[str, Any] = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=int(source.samples), desc=f"rerun {case['name']}", unit="ms", file=sys.stderr,
                   mininterval=0.5, leave=False)
    k = 0
    while not source.done(meas.stamp_ns):
        rec.add(MEASUREMENT, meas)
        rec.add(GROUND_TRUTH, truth)
        if is_due(meas.stamp_ns, src_period):
            for key, value in outputs.answer(meas).items():
                last[key] = value
                rec.add(OUTPUT_TOPICS[key], value)
        c1, c2, c3 = controller.update(meas, last["references"])
        rec.add(RATIO_COMMAND, c1)
        rec.add(VELOCITY_COMMAND, c2)
        rec.add(SLIP_COMMAND, c3)
        motor, dist, tc = last["motor"], last["disturbance"], last["tc"]
        meas, truth = plant.step(PlantCommand(T_mp=c1.T, T_ms=c2.T + c3.T, T_S1=motor.T_S1, T_S2=motor.T_S2,
                                              tc_lock=tc.lock, p1=dist.p1, p2=dist.p2, T_load=dist.T_load))
        k += 1
        if bar is not None and k % 250 == 0:
            bar.update(250)
    if bar is not None:
        bar.close()
    return rec.log()


# --------------------------------------------------------------------------------------------------
# Compare


def _flatten(summary: Mapping[str, Any]) -> dict[str, Any]:
    """Scalar figures of an analysis summary, nested dicts as dotted keys (``eta_distribution.90-95``)."""
    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                walk(f"{prefix}.{k}", v)
        elif isinstance(value, (int, float, str)) and not isinstance(value, bool):
            out[prefix] = value

    for key, value in summary.items():
        if key not in ("samples", "mode_changes"):
            walk(key, value)
    return out


def _relative(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    if a == 0.0:
        return 0.0 if b == 0.0 else math.inf
    return (b - a) / abs(a)


def _signal_diffs(la: RunLog, lb: RunLog) -> dict[str, dict[str, Any]]:
    """Per common topic: samples at common stamps and the max |b − a| of every common numeric field."""
    out: dict[str, dict[str, Any]] = {}
    for topic in sorted(set(la) & set(lb)):
        if topic == DIAGNOSTICS:
            continue
        ta = np.asarray(la[topic]["stamp_ns"], dtype=np.int64)
        tb = np.asarray(lb[topic]["stamp_ns"], dtype=np.int64)
        common, ia, ib = np.intersect1d(ta, tb, assume_unique=False, return_indices=True)
        diffs: dict[str, float] = {}
        for name in la[topic]:
            if name == "stamp_ns" or name not in lb[topic] or la[topic][name].dtype.kind != "f":
                continue
            d = np.abs(np.asarray(lb[topic][name])[ib] - np.asarray(la[topic][name])[ia])
            diffs[name] = float(np.max(d)) if d.size else math.nan
        out[topic] = {"common_samples": int(common.size), "max_abs_diff": diffs}
    return out


def compare(path_a: Path | str, path_b: Path | str, *, config: str | None = None) -> dict[str, Any]:
    """Figures of two bags side by side (``a``, ``b``, ``abs_diff`` = b − a, ``rel_diff`` = (b − a)/|a|), message
    counts per topic, and the max |b − a| of every common signal on their common stamps."""
    from empact_ws.analysis import KEYS, analyze_bag

    sa, _, la = analyze_bag(Path(path_a), config=config)
    sb, _, lb = analyze_bag(Path(path_b), config=config)
    fa, fb = _flatten(sa), _flatten(sb)
    figures: dict[str, dict[str, Any]] = {}
    for key in list(fa) + [k for k in fb if k not in fa]:
        va, vb = fa.get(key), fb.get(key)
        unit = KEYS.get(key.split(".")[0], ("", "-"))[1]
        if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
            a, b = float(va), float(vb)
            figures[key] = {"a": a, "b": b, "abs_diff": b - a, "rel_diff": _relative(a, b), "unit": unit}
        else:
            figures[key] = {"a": va, "b": vb, "same": va == vb, "unit": unit}
    counts = {t: {"a": sa["samples"].get(t, 0), "b": sb["samples"].get(t, 0)}
              for t in sorted(set(sa["samples"]) | set(sb["samples"]))}
    return {"a": str(path_a), "b": str(path_b), "figures": figures, "messages": counts,
            "signals": _signal_diffs(la, lb)}


_DETAIL = (MEASUREMENT, REFERENCES)
"""Topics whose every field's max |B-A| the table lists (the others: only their largest)."""


def format_comparison(result: Mapping[str, Any]) -> str:
    """Human-readable tables of :func:`compare`."""
    lines = [f"A: {result['a']}", f"B: {result['b']}", "",
             f"{'figure':34s} {'A':>12s} {'B':>12s} {'B-A':>12s} {'(B-A)/|A|':>10s}  unit"]
    for key, f in result["figures"].items():
        if "abs_diff" in f:
            rel = f["rel_diff"]
            rel_s = f"{100 * rel:9.3g}%" if math.isfinite(rel) else f"{rel!s:>10s}"
            lines.append(f"{key:34s} {f['a']:12.5g} {f['b']:12.5g} {f['abs_diff']:12.4g} {rel_s:>10s}  {f['unit']}")
        else:
            mark = "" if f["same"] else "  (differs)"
            lines.append(f"{key:34s} {f['a']!s:>12s} {f['b']!s:>12s}{mark}")
    lines += ["", f"{'messages per topic':40s} {'A':>9s} {'B':>9s}"]
    for topic, c in result["messages"].items():
        lines.append(f"{topic:40s} {c['a']:9d} {c['b']:9d}" + ("" if c["a"] == c["b"] else "  (differs)"))
    lines += ["", "signals on the common stamps: max |B-A| (largest field)"]
    detail: list[str] = []
    for topic, s in result["signals"].items():
        diffs = {k: v for k, v in s["max_abs_diff"].items() if math.isfinite(v)}
        if not diffs:
            lines.append(f"{topic:40s} {s['common_samples']:9d} common samples, nothing to compare")
            continue
        worst = max(diffs, key=lambda k: diffs[k])
        text = "identical" if diffs[worst] == 0.0 else f"{diffs[worst]:.4g} ({worst})"
        lines.append(f"{topic:40s} {s['common_samples']:9d} common samples, {text}")
        if topic in _DETAIL and diffs[worst] > 0.0:
            detail.append(f"{topic}: " + ", ".join(f"{k} {v:.4g}" for k, v in diffs.items()))
    return "\n".join(lines + (["", *detail] if detail else []))


# --------------------------------------------------------------------------------------------------
# CLI


def _cmd_replay(args: argparse.Namespace) -> int:
    if args.rerun:
        if args.topics or args.remap:
            raise ConfigError("--topics / --remap select what is republished; --rerun replays the source topics")
        controller = _controller_file(args.controller_params) if args.controller_params else None
        out = args.out or Path("bags") / f"{args.bag.resolve().name}_rerun_{time.strftime('%Y%m%d_%H%M%S')}"
        res = rerun(args.bag, out=out, controller=controller, config=args.config, seed=args.seed,
                    scenario=args.scenario, case=args.case, batch=args.batch, progress=not args.no_progress,
                    domain_id=args.domain)
        figures = {"bag": str(res.bag) if res.bag else None, "rerun_of": str(args.bag), "scenario": res.scenario,
                   "case": res.case, "config": res.config, "seed": res.seed, "samples": res.samples,
                   "controller": res.controller, "wall_s": round(res.wall_s, 3),
                   "mode": "batch" if args.batch else "graph"}
        if args.json:
            print(json_dumps(figures))
        else:
            where = f"; bag {res.bag} (compare: empact compare {args.bag} {res.bag})" if res.bag else ""
            print(f"re-ran {res.scenario}/{res.case} ({res.samples} samples, {res.wall_s:.1f} s wall) on the inputs "
                  f"of {args.bag}{where}")
        return 0
    for name in ("out", "controller_params", "scenario", "case", "config", "seed"):
        if getattr(args, name) is not None:
            raise ConfigError(f"--{name.replace('_', '-')} applies to --rerun only")
    if args.batch:
        raise ConfigError("--batch applies to --rerun only")
    result = play(args.bag, topics=args.topics, remap=parse_remaps(args.remap or []), rate=args.rate,
                  lockstep=args.lockstep, domain_id=args.domain, wait_for_subscribers_s=args.wait_for_subscribers,
                  progress=not args.no_progress)
    if args.json:
        print(json_dumps({"published": result.published, "wall_s": round(result.wall_s, 3),
                          "span_s": round(result.span_s, 6), "interrupted": result.interrupted}))
    else:
        print(f"published {sum(result.published.values())} messages on {len(result.published)} topics "
              f"({result.span_s:.3f} s of recording in {result.wall_s:.2f} s wall)", file=sys.stderr)
    return 130 if result.interrupted else 0


def _cmd_compare(args: argparse.Namespace) -> int:
    result = compare(args.bag_a, args.bag_b, config=args.config)
    if args.json:
        print(json_dumps(result))
    else:
        print(format_comparison(result))
    return 0


def register(subparsers: Any) -> None:
    """Add ``replay`` and ``compare`` to the ``empact`` command (api.md §6)."""
    p = subparsers.add_parser(
        "replay", help="republish a bag over DDS, or re-run the controllers on its recorded inputs",
        description="Without --rerun: republish the bag's messages as recorded (raw, recorded types and QoS), "
        "filtered and remapped, at --rate X times the recorded rate or --lockstep as fast as subscribers "
        "acknowledge. With --rerun: drive live plant and controllers with the bag's recorded references, "
        "motor/TC/disturbance commands and driver signals, and record a new bag.")
    p.add_argument("bag", type=Path, help="bag directory (or its .mcap file)")
    p.add_argument("--topics", nargs="+", metavar="T", help="republish only these topics (default: all)")
    p.add_argument("--remap", nargs="+", metavar="FROM:=TO", help="publish topic FROM as TO")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--rate", type=float, default=1.0, metavar="X", help="X times the recorded rate (default 1)")
    pace.add_argument("--lockstep", action="store_true", help="as fast as possible, stamp by stamp, waiting for acks")
    p.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                   help="wait up to S seconds for a subscriber on every topic before playing")
    p.add_argument("--domain", type=int, help="ROS domain id (default: $ROS_DOMAIN_ID or 0)")
    p.add_argument("--rerun", action="store_true", help="re-run the closed loop on the bag's recorded inputs")
    p.add_argument("--bag", dest="out", type=Path, help="--rerun: bag to record (default bags/<name>_rerun_<time>)")
    p.add_argument("--controller-params", type=Path, metavar="FILE",
                   help="--rerun: YAML of controller parameters over the recorded case's")
    p.add_argument("--config", help="--rerun: plant parameter set (default: the one named in the bag)")
    p.add_argument("--scenario", help="--rerun: scenario of the initial point (default: the one named in the bag)")
    p.add_argument("--case", help="--rerun: case of that scenario (default: the one named in the bag)")
    p.add_argument("--seed", type=int, help="--rerun: sensor-noise seed (default: the bag's, else the scenario's)")
    p.add_argument("--batch", action="store_true", help="--rerun without ROS (batch runner loop)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print what was done as JSON")
    p.set_defaults(func=_cmd_replay)

    c = subparsers.add_parser("compare", help="figures of two bags side by side with their differences",
                              description="Analyse two bags (as `empact analyze`) and print their figures side by "
                              "side with absolute and relative differences, message counts per topic and the "
                              "largest difference of every common signal on their common stamps.")
    c.add_argument("bag_a", type=Path, help="first bag (A)")
    c.add_argument("bag_b", type=Path, help="second bag (B)")
    c.add_argument("--config", help="plant parameter set for both (default: the one named in each bag)")
    c.add_argument("--json", action="store_true", help="print the comparison as JSON on stdout")
    c.set_defaults(func=_cmd_compare)
