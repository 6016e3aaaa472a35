"""The ``mrtabench`` command line: thin parsing over library calls.

Each command lives in a module of :mod:`mrtabench.commands` exposing
``register(subparsers)``; the module names are listed in ``COMMAND_MODULES``. Bad
input exits with status 2 and a one-line message (no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__

COMMAND_MODULES = (
    "mrtabench.commands.core",
    "mrtabench.commands.campaigns",
    "mrtabench.commands.replay",
    "mrtabench.commands.reference",
    "mrtabench.commands.analysis",
    "mrtabench.commands.compiling",
)


class CliError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2
        raise CliError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="mrtabench", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"mrtabench {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyError as exc:
        text = exc.args[0] if exc.args else ""
        if not (isinstance(text, str) and " " in text):
            raise  # a bare missing key ('view') is a bug in mrtabench, not bad input: keep the traceback
        print(f"error: {text}", file=sys.stderr)
        return 2
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
