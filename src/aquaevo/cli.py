"""The ``aquaevo`` command line. It only parses, calls and prints."""

from __future__ import annotations

import argparse
import json
import sys


def _validate(args: argparse.Namespace) -> int:
    from aquaevo.validate import format_table, run_checks, summary

    checks = run_checks()
    doc = summary(checks)
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(format_table(checks))
    return 0 if doc["passed"] else 1


def _bench(args: argparse.Namespace) -> int:
    from aquaevo.bench import format_bench, run_bench

    result = run_bench(threads=args.threads, repeats=args.repeats)
    print(json.dumps(result, indent=2) if args.json else format_bench(result))
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aquaevo",
        description="Artificial creatures that learn to swim in a virtual underwater environment.",
    )
    from aquaevo import __version__

    parser.add_argument("--version", action="version", version=f"aquaevo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("validate", help="run closed-form physics checks through MuJoCo")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=_validate)
    p = sub.add_parser("bench", help="measure simulation throughput (ratios taken in one run)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="threads for the population batch (default: all cores)")
    p.add_argument("--repeats", type=_positive_int, default=3,
                   help="timed repeats of each measurement; the best is kept (default 3)")
    p.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
