"""The ``workbench`` command line.

Each pipeline stage adds its own subcommands from a ``commands`` module with a
``register(subparsers)`` function, so this file only dispatches. Command modules
import their heavy dependencies inside the handlers: ``workbench --help`` stays
fast and never loads the widget stack.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

# Stage command modules, in the order of the pipeline.
COMMAND_MODULES = (
    "workbench.capture.commands",      # record, measure
    "workbench.recognition.commands",  # train, recognize, evaluate, bench
    "workbench.pipeline.commands",     # exaggerate
    "workbench.labserver",             # lab, info, node-tools
)


def build_parser() -> argparse.ArgumentParser:
    from workbench import __version__

    parser = argparse.ArgumentParser(
        prog="workbench",
        description=(
            "The cartoon-motion workbench: record one gesture, train a recognizer "
            "from it, and exaggerate a motion-captured character."
        ),
    )
    parser.add_argument("--version", action="version", version=f"workbench {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for name in COMMAND_MODULES:
        import_module(name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:
        # Ctrl-C at any moment, start-up included (the imports take a while):
        # no traceback, the shell's usual status.
        return 130


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    # Commands that hand options on to another program (``lab`` to JupyterLab)
    # set ``passthrough``; for every other command an unknown option is an error.
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        if getattr(args, "passthrough", False):
            args.jupyter_args = [*args.jupyter_args, *unknown]
        else:
            parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    if getattr(args, "handler", None) is None:
        parser.print_help()
        return 0 if args.command is None else 2
    try:
        result = args.handler(args)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
    except (ValueError, OSError) as error:
        # Bad input and missing files are the user's to fix: one clear line,
        # no traceback. Anything else is a bug and keeps its traceback.
        print(f"workbench {args.command}: error: {error}", file=sys.stderr)
        return 1
    return int(result or 0)


if __name__ == "__main__":
    raise SystemExit(main())
