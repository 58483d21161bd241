"""`accmocap` command line: one module per subcommand in accmocap/commands/.

Each command module has ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
Errors a person can act on are raised as ``UserError`` (``DecodeError`` is one) and printed as
one line on stderr with exit status 2; never a traceback. Nothing heavy is imported here: a
command imports what it needs when it runs.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from accmocap import __version__
from accmocap.commands import one_blas_thread
from accmocap.errors import UserError

# Order is the order `accmocap --help` lists them.
COMMANDS = [
    "serve",
    "worker",
    "upload",
    "simulate",
    "decode",
    "calibrate_range",
    "export",
    "import_",
    "retime",
    "openapi",
]
# a module named after a keyword ends in "_"; the command drops it (import_ -> import)


def _load(name: str):
    try:
        return importlib.import_module(f"accmocap.commands.{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"accmocap.commands.{name}":
            return None
        raise


def _names() -> set[str]:
    return {name.rstrip("_").replace("_", "-") for name in COMMANDS}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; ``only`` (a command's name) adds just that command's arguments: `accmocap
    simulate`'s pull in the simulator's parameter table (pydantic, 0.1 s), which `accmocap
    decode` has no use for (issue 9 item 8). Every command is listed either way."""
    parser = argparse.ArgumentParser(
        prog="accmocap",
        description="Low-cost accelerometer motion capture over a sound card.",
    )
    parser.add_argument("--version", action="version", version=f"accmocap {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = _load(name)
        if module is None:
            continue
        command = name.rstrip("_").replace("_", "-")
        p = sub.add_parser(command, help=module.HELP, description=module.HELP)
        if only is None or only == command:
            module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    one_blas_thread()  # before any command imports numpy: decode, calibrate-range, serve's worker
    # the command is the first word that is not an option (the top level has no valued options)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(only=command if command in _names() else None)
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except UserError as exc:  # DecodeError is one
        print(f"accmocap {args.command}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        # the commands write through accmocap.commands.outputs, which names the output and what
        # to do; a path met elsewhere (an input) that the system refused is still one sentence
        if exc.filename is None:
            raise
        print(
            f"accmocap {args.command}: {exc.filename}: {exc.strerror or exc}",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print(f"accmocap {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
