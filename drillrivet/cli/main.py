"""The ``drillrivet`` command line.

Each subcommand lives in ``drillrivet/cli/commands/<name>.py`` with two functions:
``add_parser(subparsers)`` (argparse only, no heavy imports) and ``run(args) -> int``.
Heavy imports (numpy-heavy code, pydrake) happen inside ``run`` so that ``--help`` is fast.
Any :class:`drillrivet.foundation.errors.DrillrivetError` becomes one line on stderr and exit code 1
(as does an OS error writing standard output); a bad option value is refused by the parser
(exit 2); exit 3 means a run completed with some items failing (``ik --batch --keep-going``).
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: subcommand name -> module in drillrivet.cli.commands
COMMANDS = ("ik", "adjust", "calibrate", "normal", "crosscheck", "fk", "derive", "check", "view", "report",
            "gallery")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drillrivet",
        description="Posture IK and rangefinder calibration for gantry drilling-riveting machines "
                    "(mm and degrees at every edge).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"drillrivet.cli.commands.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from drillrivet.foundation.errors import DrillrivetError

    try:
        rc = int(args.run(args) or 0)
        sys.stdout.flush()
        return rc
    except DrillrivetError as exc:
        print(f"drillrivet {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. `drillrivet ik --all-branches | head`
        _silence_stdout()
        return 141
    except OSError as exc:   # standard output on a full disk, a closed terminal...
        _silence_stdout()
        where = exc.filename or "standard output"
        print(f"drillrivet {args.command}: error: cannot write {where}: {exc.strerror or exc}",
              file=sys.stderr)
        return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush raises nothing more."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
