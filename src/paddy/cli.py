"""`paddy`: the command line of the core library (plan, simulate, bench, ...).

A thin shell: each subcommand lives in its own module under `paddy.commands`, parses its
arguments, calls one core function and prints. Modules are imported only when their
subcommand runs, so `paddy plan` never pays for torch.

Exit status: 0 done; 2 bad input: a command-line usage error (argparse), or any
`PaddyError` (a field, route, configuration or output folder the command cannot use), which
becomes one line on stderr, `paddy COMMAND: error: MESSAGE`; 3 `paddy simulate` drove the
route but did not finish it or crossed the levee (its files are written); 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from types import ModuleType

from paddy.errors import PaddyError

COMMANDS: dict[str, tuple[str, str]] = {
    "plan": ("paddy.commands.plan", "plan a complete-coverage route for a field"),
    "simulate": ("paddy.commands.simulate", "drive a route or planned field in the simulator"),
    "bench": ("paddy.commands.bench", "run a benchmark and print its figures as JSON"),
    "bag": ("paddy.commands.bag", "what a recorded bag holds; rebuild one cut off by a crash"),
    "report": ("paddy.commands.report", "report the metrics and figures of a run from its bag"),
}
"""Subcommand name -> (module, one-line help). Each module defines
`add_arguments(parser)` and `run(args) -> int`."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="paddy", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        command = sub.add_parser(name, help=help_text, description=help_text)
        command.set_defaults(_module=module)
        _load(module).add_arguments(command)
    return parser


def _load(module: str) -> ModuleType:
    return importlib.import_module(module)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(_load(args._module).run(args) or 0)
    except PaddyError as exc:
        message = " ".join(line.strip() for line in str(exc).splitlines())  # one line, always
        print(f"paddy {args.command}: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"paddy {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
