"""``python -m tailsitter_bringup.campaign FILE [--workers N] [--address ADDR] [--out DIR] [--resume]``

Exit codes: 0 every run flew to a verdict (success or failed), 1 some runs are ``error`` rows
(a run raised or its worker died), 2 usage or configuration error (the message names the bad
key; nothing flown), 130 interrupted (Ctrl-C or SIGTERM: the rows finished are in runs.csv,
``--resume`` flies the rest).
"""
from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from .driver import Plan, check, fly, plan, summarise, write_inputs
from .engine import EngineError, ray_cluster
from .schema import CampaignFileError, campaign_path, load_campaign

EXIT_OK, EXIT_ERRORS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
PROG = "python -m tailsitter_bringup.campaign"


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG, description="Fly a campaign of in-process flights on Ray and summarise it (docs/campaigns.md).",
        epilog="exit codes: 0 every run has a verdict, 1 some runs are error rows, 2 usage or configuration "
               "error, 130 interrupted")
    p.add_argument("file", type=campaign_path, metavar="FILE",
                   help="campaign file (YAML), or the name of a shipped one (tailsitter_bringup/campaigns: "
                        "smoke, robustness)")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="CPUs of the local Ray (default: all of this machine's); not with --address")
    p.add_argument("--address", metavar="ADDR",
                   help="join this Ray cluster (e.g. 10.0.0.5:6379 or auto) instead of starting a local Ray")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="output folder (default runs/campaign-<name>-<UTC time>)")
    p.add_argument("--resume", action="store_true", help="fly only the runs --out DIR's runs.csv lacks")
    return p


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.address is not None and args.workers is not None:
        parser().error("--workers sets the local Ray's CPUs; with --address the cluster's CPUs are used")
    if args.resume and args.out is None:
        parser().error("--resume needs --out DIR, the folder of the campaign to continue")
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _run(args)
    except KeyboardInterrupt:
        print(f"\n{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    p = None
    try:
        out = args.out or Path("runs") / f"campaign-{load_campaign(args.file).name}-" \
                                         f"{time.strftime('%Y%m%d-%H%M%S', time.gmtime())}"
        campaign = check(args.file, out, args.resume)  # a bad file or --out exits here, before Ray starts
        # A resumed campaign is planned first (its runs.csv is checked against the runs; a finished
        # one needs no Ray); a new one once Ray is up, while the workers import the flight code (a
        # combination of keys that fails although each passed alone exits 2 from there).
        p = plan(args.file, out, args.resume, campaign) if args.resume else None
        if p is None or p.todo:
            with ray_cluster(args.workers, args.address) as cpus:
                p = p or plan(args.file, out, args.resume, campaign)
                _announce(p)
                write_inputs(p)  # once Ray is up: a failed start leaves no folder to --resume
                fly(p, cpus)
        else:
            _announce(p)
            write_inputs(p)
    except CampaignFileError as err:  # nothing flown, nothing written
        print(f"{PROG}: configuration error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except EngineError as err:
        print(f"{PROG}: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        if p is None:  # before the campaign was planned: main says "interrupted"
            raise
        print(f"\n{PROG}: interrupted; {len(p.done)} of {len(p.runset.runs)} runs are in "
              f"{p.out_dir / 'runs.csv'}; --resume --out {p.out_dir} flies the rest", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(summarise(p))
    print(f"\nsummary.md, runs.csv and figures in {p.out_dir}", file=sys.stderr)
    return EXIT_ERRORS if any(verdict == "error" for verdict in p.done.values()) else EXIT_OK


def _announce(p: Plan) -> None:
    print(f"campaign {p.campaign.name}: {len(p.runset.runs)} runs, {len(p.todo)} to fly, "
          f"{len(p.runset.configs)} configurations; output folder {p.out_dir}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
