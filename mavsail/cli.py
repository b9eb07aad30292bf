"""The ``mavsail`` command line: ``mavsail run`` starts the boat, ``mavsail sim FILE`` runs a scenario.

Each subcommand's flags and behaviour live with the code that owns them (``add_arguments`` / ``main``);
this module only dispatches. Usage errors exit with code 2 and one clear line, as argparse does.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

# subcommand -> module providing add_arguments(parser) and main(args) -> int
_SUBCOMMANDS = {
    "run": ("mavsail.shell.run", "start the boat: a real-time MAVLink vehicle for ground stations"),
    "sim": ("mavsail.simcli", "run a scenario file (sim/*.toml) offline and write its CSV and PNG"),
}


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every subcommand registered."""
    from mavsail import __version__

    parser = argparse.ArgumentParser(prog="mavsail", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"mavsail {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module_name, help_text) in _SUBCOMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._module.main(args) or 0)
    except KeyboardInterrupt:
        return 0
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
