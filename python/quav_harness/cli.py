"""``quav-harness``: one parser, one subcommand per study; each command lives in its own folder.

    quav-harness [--version] [-q] COMMAND [options]     (quav-harness COMMAND --help)

    reproduce    the paper's cases 1-3            (quav_harness.reproduce.command)
    run          a scenario file                  (quav_harness.reproduce.command)
    bounds       the finite-time bounds checks    (quav_harness.bounds.command, docs/bounds.md)
    tune         gain tuning with Optuna          (quav_harness.tune.command, docs/tuning.md)
    robustness   Monte Carlo under faults         (quav_harness.studies.robustness, docs/robustness.md)
    longflight   an hour of flight                (quav_harness.studies.longflight, docs/robustness.md)
    linear       the PID baseline's linear design (quav_harness.studies.linear, docs/controllers.md)
    margins      attitude-loop margins with delay and rotor lag (quav_harness.studies.margins, docs/robustness.md)
    design       a preset for a vehicle           (quav_harness.design.command, docs/vehicles.md)

Every command is a real argparse subparser: its module's ``setup_*(parser)`` adds the
arguments and ``set_defaults(func=...)`` names the function that runs it. Only the
module of the command on the command line is imported (bounds pulls in SciPy's
integrators, linear python-control), so ``quav-harness --help`` and ``reproduce`` do
not pay for the others.

Exit status, the same for every command (each --help says what 1 means there): 0 done;
1 a failure, or a missing optional dependency (the message gives the ``pip install``
command); 2 bad input (one line on stderr naming the field and what is allowed); 130
interrupted (Ctrl-C; robustness and longflight write what they have first).
"""

from __future__ import annotations

import argparse
import importlib
import shlex
import sys
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import quav_harness
from quav_harness.common.cli_args import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    MissingDependency,
    OneLineParser,
    exit_codes,
)
from quav_harness.common.errors import InputError
from quav_harness.scenario.schema import ScenarioError

__all__ = ["main", "build_parser", "COMMANDS"]


#: command -> (module, the function adding its arguments, the function running it, one-line help)
COMMANDS: dict[str, tuple[str, str, str, str]] = {
    "reproduce": ("quav_harness.reproduce.command", "setup_reproduce", "run_reproduce",
                  "fly the paper's cases 1-3 (Section IV)"),
    "run": ("quav_harness.reproduce.command", "setup_run", "run_run", "fly a scenario file"),
    "bounds": ("quav_harness.bounds.command", "setup_parser", "run", "check the paper's finite-time bounds"),
    "tune": ("quav_harness.tune.command", "setup_parser", "run", "tune the gains over several scenarios (Optuna)"),
    "robustness": ("quav_harness.studies.robustness.command", "setup_parser", "run",
                   "Monte Carlo robustness study under faults"),
    "longflight": ("quav_harness.studies.longflight", "setup_parser", "run",
                   "an hour of flight: adaptation drift with and without bounds"),
    "linear": ("quav_harness.studies.linear", "setup_parser", "run",
               "the PID baseline's linear design: margins and rise times per loop"),
    "margins": ("quav_harness.studies.margins", "setup_parser", "run",
                "linearised margins of the attitude laws with measurement delay and rotor lag"),
    "design": ("quav_harness.design.command", "setup_parser", "run",
               "a preset for a vehicle: the paper's gains scaled by the law, a short robust search, a report"),
}


def _err(msg: str) -> None:
    print(f"quav-harness: error: {msg}", file=sys.stderr, flush=True)


def build_parser(commands: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The ``quav-harness`` parser; the arguments of ``commands`` (default: all) are added.

    Every command is listed (with its help line) either way; a command whose arguments are
    not added only parses when it is one of ``commands``.
    """
    load = set(COMMANDS) if commands is None else set(commands)
    parser = OneLineParser(prog="quav-harness",
                           description="Reproduce and explore the ASMC/ARSMC cascaded quadrotor controller.",
                           epilog=exit_codes("a failure (each command's --help says which)"))
    parser.add_argument("--version", action="version", version=f"%(prog)s {quav_harness.__version__}")
    # its own dest: a subcommand's --quiet default must not overwrite this one
    parser.add_argument("--quiet", "-q", dest="quiet_all", action="store_true",
                        help="no progress output (the same as the command's --quiet)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for name, (module, setup, run, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name in load:
            mod = importlib.import_module(module)
            getattr(mod, setup)(p)
            p.set_defaults(func=getattr(mod, run))
    return parser


def _command_in(argv: Sequence[str]) -> str | None:
    """The command named on the command line (the first word that is not a top-level option)."""
    for a in argv:
        if not a.startswith("-"):
            return a if a in COMMANDS else None
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """``quav-harness COMMAND ...``: parse the command line, run the command, return its exit status."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    name = _command_in(args_list)
    try:
        parser = build_parser([name] if name else [])
    except ImportError as exc:  # a broken install, not bad input
        _err(f"the {name} command is not available ({COMMANDS[name or ''][0]}: {exc})")
        return EXIT_FAILED
    args = parser.parse_args(args_list)
    if args.quiet_all and hasattr(args, "quiet"):
        args.quiet = True
    args.command_line = shlex.join(["quav-harness", *args_list])
    func: Callable[[argparse.Namespace], Any] = args.func
    try:
        return int(func(args))
    except InputError as exc:  # every bad file or value (scenario, preset, vehicle, objective, space, tune)
        text = str(exc).splitlines()[0] if str(exc) else f"invalid input ({type(exc).__name__})"
        src = str(getattr(args, "scenario", "") or "") if isinstance(exc, ScenarioError) else ""
        if src and not text.startswith(src):
            text = f"{src}: {text}"
        _err(text)
        return EXIT_USAGE
    except MissingDependency as exc:
        _err(str(exc))
        return EXIT_FAILED
    except KeyboardInterrupt:
        _err("interrupted")
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
