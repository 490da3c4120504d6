"""``python bringup.py --phase P [options]``: run a phase, print a summary, exit 0/1/2/130.

Exit codes: 0 the phase succeeded, 1 the flight failed (crash, divergence, a criterion
missed), 2 usage or configuration error (the message names the bad input), 130 interrupted
(Ctrl-C / SIGINT / SIGTERM: metrics.json covers the steps flown, if any). Without
``--inprocess`` the phase runs as the ROS graph (tailsitter_bringup.graph.orchestrator.run_graph);
with it, sim, identifiers and controller run in this process (tailsitter_bringup.flight.runner).
Either way ``--out DIR`` receives ``metrics.json`` and the resolved ``config.yaml``.
"""
from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time
import typing
from pathlib import Path

from pydantic import BaseModel
from tailsitter_sim import SimConfig
from tailsitter_sim.perturbation import Perturbation

from .graph.bag import run_folder_problem
from .flight.config import PHASES, PhaseConfigError, load_phase
from .flight.metrics import PAPER_SEGMENTS, PAPER_TABLE7, write_metrics

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
TURBULENCE = typing.get_args(SimConfig.model_fields["turbulence"].annotation)  # the schema's levels


def positive_float(text: str) -> float:
    value = float(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def domain_id(text: str) -> int:
    value = int(text)
    if not 0 <= value <= 232:
        raise argparse.ArgumentTypeError(f"must be a ROS domain id in 0..232, got {text}")
    return value


def _perturbation_keys(model=Perturbation, prefix: str = "") -> list[str]:
    """The dotted keys of ``sim.perturbation`` that hold a number (``surface_effectiveness.delta_e``)."""
    keys = []
    for name, field in model.model_fields.items():
        if isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel):
            keys += _perturbation_keys(field.annotation, f"{prefix}{name}.")
        else:
            keys.append(prefix + name)
    return keys


PERTURBATION_KEYS = tuple(_perturbation_keys())


def perturbation_item(text: str) -> tuple[str, float]:
    """``KEY=VALUE`` of ``--perturb``: a key of sim.perturbation and a number (range checked by the schema)."""
    key, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    if key not in PERTURBATION_KEYS:
        raise argparse.ArgumentTypeError(f"unknown key {key!r}; keys: {', '.join(PERTURBATION_KEYS)}")
    try:
        return key, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{key}: {value!r} is not a number") from None


def node_replacement(text: str) -> tuple[str, str]:
    """``ROLE=MODULE`` of ``--node``; the role and module are checked by
    ``graph.orchestrator.node_modules`` (exit 2 naming them)."""
    role, sep, module = text.partition("=")
    if not sep or not role or not module:
        raise argparse.ArgumentTypeError(f"expected ROLE=MODULE (e.g. awpid=my_pkg.my_node), got {text}")
    return role, module


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="bringup.py", description="Fly one phase of the tail-sitter SIL and report its verdict.",
        epilog="exit codes: 0 phase succeeded, 1 flight failed, 2 usage or configuration error, "
               "130 interrupted")
    p.add_argument("--phase", choices=PHASES, help="shipped phase file (tailsitter_bringup/phases)")
    p.add_argument("--config", type=Path, metavar="FILE", help="a phase YAML file instead of the shipped one")
    p.add_argument("--preset", default="default", metavar="NAME",
                   help="preset of the phase file: 'default' (tuned gains) or e.g. 'paper' (the paper's tables)")
    p.add_argument("--duration", type=positive_float, metavar="S", help="override duration_s (s)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of everything random (default 0)")
    p.add_argument("--out", type=Path, metavar="DIR", help="run folder (default runs/<phase>-<UTC time>)")
    p.add_argument("--turbulence", choices=TURBULENCE, help="Dryden turbulence level (overrides sim.turbulence)")
    p.add_argument("--sensor-noise", action="store_true", help="switch the sim's seeded sensor noise on")
    p.add_argument("--perturb", type=perturbation_item, action="append", default=[], metavar="KEY=VALUE",
                   help="set sim.perturbation.KEY of the plant (repeatable), e.g. mass_scale=1.25, "
                        "surface_effectiveness.delta_e=0.5, cm0_offset=-0.02")
    p.add_argument("--inprocess", action="store_true", help="run in one process without ROS")
    p.add_argument("--realtime", action="store_true", help="ROS graph: wall-clock stepping instead of lockstep")
    p.add_argument("--domain-id", type=domain_id, metavar="N", help="ROS graph: ROS_DOMAIN_ID (default: a free one)")
    p.add_argument("--node", type=node_replacement, action="append", default=[], metavar="ROLE=MODULE",
                   help="ROS graph: run node ROLE (sim, wnn_id or awpid) as python -m MODULE, a node of "
                        "your own (docs/extending.md); repeatable")
    p.add_argument("--report", action="store_true",
                   help="ROS graph: write figures and report.md into <out>/report at the end (tailsitter_bringup.analysis.report)")
    return p


def overrides_from(args: argparse.Namespace) -> dict:
    """The nested phase overrides the flags ask for."""
    out: dict = {}
    if args.duration is not None:
        out["duration_s"] = args.duration
    sim: dict = {}
    if args.turbulence is not None:
        sim["turbulence"] = args.turbulence
    if args.sensor_noise:
        sim["sensor_noise"] = {"enabled": True}
    for key, value in args.perturb:
        *sections, name = key.split(".")
        node = sim.setdefault("perturbation", {})
        for section in sections:
            node = node.setdefault(section, {})
        node[name] = value
    if sim:
        out["sim"] = sim
    return out


def summary_table(metrics: dict) -> str:
    """The printed summary: verdict, criteria, tracking RMS and identification RMS beside
    the paper's Table 7 where it has a number."""
    paper = PAPER_TABLE7.get(metrics["phase"], {})
    lines = [f"phase {metrics['phase']} ({metrics['backend']}, seed {metrics['seed']}): "
             f"{metrics['verdict'].upper()}   {metrics['steps']} steps, "
             f"{metrics['sim_time_s']:.2f} s sim in {metrics['wall_time_s']:.2f} s wall", "",
             f"{'criterion':30s} {'value':>10s} {'threshold':>10s} {'unit':6s} result"]
    for c in metrics["criteria"]:
        value = "n/a" if c["value"] is None else f"{c['value']:.4g}"
        bound = "> " if c.get("bound") == "lower" else ""  # a lower bound, else value < threshold
        lines.append(f"{c['name']:30s} {value:>10s} {bound + format(c['threshold'], '.4g'):>10s} {c['unit']:6s} "
                     f"{'pass' if c['passed'] else 'FAIL'}")
    if metrics["tracking_rms"]:
        lines += ["", f"{'tracking RMS':14s} {'value':>10s} {'paper T7':>10s}"]
        for name, value in metrics["tracking_rms"].items():
            ref = f"{paper[name]:.3f}" if name in paper else ""
            lines.append(f"{name:14s} {value:>10.4f} {ref:>10s}")
    for mode, table in (metrics.get("segment_tracking_rms") or {}).items():
        paper_row = PAPER_TABLE7.get(PAPER_SEGMENTS[mode], {})
        lines += ["", f"{mode + ' RMS':14s} {'value':>10s} {'paper T7':>10s}  ({PAPER_SEGMENTS[mode]})"]
        for name, value in table.items():
            if name in paper_row:
                lines.append(f"{name:14s} {value:>10.4f} {paper_row[name]:>10.3f}")
    ident = metrics.get("identification_rms") or {}
    if ident:
        names = list(next(iter(ident.values())))
        lines += ["", f"{'identification RMS':18s} " + " ".join(f"{n:>8s}" for n in names)]
        for who, row in ident.items():
            lines.append(f"{who:18s} " + " ".join(f"{row[n]:8.4f}" for n in names))
        if metrics["phase"] == "identification":
            lines.append(f"{'paper T7 (Fig. 8)':18s} " + " ".join(
                f"{paper[n]:8.3f}" if n in paper else f"{'':8s}" for n in names))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)  # exits 2 naming a bad flag or value
    if args.phase is None and args.config is None:
        parser().error("one of --phase or --config is required")
    if args.report and args.inprocess:
        parser().error("--report needs the ROS graph's recording; --inprocess writes no bag")
    if args.node and args.inprocess:
        parser().error("--node swaps a node of the ROS graph; --inprocess runs none")
    try:
        cfg = load_phase(args.config or args.phase, args.preset, overrides_from(args))
    except PhaseConfigError as err:
        print(f"bringup.py: configuration error: {err}", file=sys.stderr)
        return EXIT_USAGE
    if args.phase is not None and cfg.phase != args.phase:
        print(f"bringup.py: --phase {args.phase} but {args.config} is a {cfg.phase} phase", file=sys.stderr)
        return EXIT_USAGE
    out_dir = args.out or Path("runs") / f"{cfg.phase}-{time.strftime('%Y%m%d-%H%M%S', time.gmtime())}"
    if args.inprocess:
        from .flight.runner import run_inprocess

        problem = run_folder_problem(out_dir)  # run_graph checks the same for the graph
        if problem:  # never overwrite another run's recording or metrics
            print(f"bringup.py: --out {problem}", file=sys.stderr)
            return EXIT_USAGE
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "config.yaml").write_text(cfg.resolved_yaml())
        stop = threading.Event()  # Ctrl-C / SIGTERM end the flight between two steps
        previous = {signum: signal.signal(signum, lambda *_: stop.set())
                    for signum in (signal.SIGINT, signal.SIGTERM)}
        try:
            result = run_inprocess(cfg, args.seed, stop)
        except KeyboardInterrupt:
            print("bringup.py: interrupted before the first step; no metrics", file=sys.stderr)
            return EXIT_INTERRUPTED
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
        metrics = result.metrics
        write_metrics(metrics, out_dir)
        if result.interrupted:
            print(f"bringup.py: interrupted after {metrics['steps']} steps; metrics.json covers "
                  "them", file=sys.stderr)
            code = EXIT_INTERRUPTED
        else:
            code = EXIT_OK if metrics["verdict"] == "success" else EXIT_FAILED
    else:
        from .graph.orchestrator import node_modules, run_graph

        roles = [role for role, _ in args.node]
        if len(set(roles)) != len(roles):
            print(f"bringup.py: --node names a role twice: {', '.join(roles)}", file=sys.stderr)
            return EXIT_USAGE
        try:
            modules = node_modules(dict(args.node))
        except ValueError as err:
            print(f"bringup.py: {err}", file=sys.stderr)
            return EXIT_USAGE
        if cfg.command_source is not None:
            print(f"bringup.py: command_source {cfg.command_source!r} flies in process (--inprocess, a campaign); "
                  "through the graph, run your controller as a node: --node awpid=MODULE", file=sys.stderr)
            return EXIT_USAGE
        result = run_graph(cfg, out_dir=out_dir, seed=args.seed, realtime=args.realtime,
                           domain_id=args.domain_id, modules=modules)
        if result.error:
            print(f"bringup.py: {result.error}", file=sys.stderr)
        metrics, code = result.metrics, result.exit_code
    if metrics is not None:
        print(summary_table(metrics))
        print(f"\nrun folder: {out_dir}")
        if args.report:
            from .analysis.report import main as write_report

            report_code = write_report([str(out_dir)])
            if report_code and code == EXIT_OK:  # the flight's own failure comes first
                code = report_code
    return code


if __name__ == "__main__":
    sys.exit(main())
