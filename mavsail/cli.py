"""The ``mavsail`` command line: ``mavsail run`` starts the boat, ``mavsail sim FILE`` runs a scenario.

Each subcommand's flags and behaviour live with the code that owns them (``add_arguments`` / ``main``);
this module only dispatches. Usage errors exit with code 2 and print one clear line (no usage block).

Only the chosen subcommand's module is imported: ``mavsail run`` does not pay for the offline
simulator's imports, and a broken ``sim`` cannot break ``run``. With no recognisable subcommand
(``mavsail --help``, a typo) every subcommand is listed from the table below, without importing any.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Collection, Sequence

# subcommand -> module providing add_arguments(parser) and main(args) -> int
_SUBCOMMANDS = {
    "run": ("mavsail.shell.run", "start the boat: a real-time MAVLink vehicle for ground stations"),
    "sim": ("mavsail.shell.simcli", "run a scenario file (sim/*.toml) offline and write its CSV and PNG"),
}


class OneLineErrorParser(argparse.ArgumentParser):
    """An argparse parser whose usage errors are one line: what was wrong and where help is (exit code 2).

    For every command of the project, ``tools/`` included."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def chosen_command(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (the first argument that is not an option), or None.

    The top-level options (``--help``, ``--version``) take no value, so the first non-option is the
    subcommand.
    """
    for arg in argv:
        if arg == "--":
            return None
        if not arg.startswith("-"):
            return arg if arg in _SUBCOMMANDS else None
    return None


_NEGATIVE_VALUE = re.compile(r"-\.?\d")


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """``--home -33.86,151.2`` as ``--home=-33.86,151.2``: argparse takes a word starting with ``-`` for a
    flag unless it is a single negative number, so a southern or western home typed as such fails with
    "expected one argument". No flag of the project starts with a digit, so a word after a long flag
    that starts with ``-`` and a digit (or ``-.`` and a digit) is that flag's value."""
    out: list[str] = []
    for arg in argv:
        if (out and _NEGATIVE_VALUE.match(arg) and out[-1].startswith("--") and "=" not in out[-1]
                and out[-1] != "--"):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


class _VersionAction(argparse.Action):
    """``--version``: the version, then which core steps the paper boat's yaw (imported only when asked)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 default: str = argparse.SUPPRESS) -> None:
        super().__init__(option_strings, dest=dest, default=default, nargs=0,
                         help="show the version and the yaw stepper's core (compiled or Python), and exit")

    def __call__(self, parser, namespace, values, option_string=None):  # type: ignore[no-untyped-def]
        from mavsail import __version__
        from mavsail.model.stepper import COMPILED_CORE

        core = ("compiled (mavsail.model._stepcore)" if COMPILED_CORE
                else "pure Python (the C extension is not built, or MAVSAIL_PURE_PYTHON is set)")
        parser.exit(message=f"mavsail {__version__}\nyaw stepper core: {core}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the top-level parser; register the flags of ``command`` only (of every subcommand if None).

    Every subcommand appears in ``mavsail --help`` either way; only those registered import their module.
    """
    return _parser(_SUBCOMMANDS if command is None else (command,))


def _parser(registered: Collection[str]) -> argparse.ArgumentParser:
    parser = OneLineErrorParser(prog="mavsail", description=__doc__.splitlines()[0].replace("``", "`"))
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module_name, help_text) in _SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name in registered:
            module = importlib.import_module(module_name)
            module.add_arguments(p)
            p.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    argv = join_negative_values(sys.argv[1:] if argv is None else argv)
    command = chosen_command(argv)
    # no subcommand found: argparse prints the help or the usage error, which needs no module
    parser = _parser(() if command is None else (command,))
    args = parser.parse_args(argv)
    try:
        return int(args._module.main(args) or 0)
    except KeyboardInterrupt:
        # ``run`` stops cleanly on Ctrl-C itself (exit 0); one caught here came before it could, or is
        # another command's, which was cut short: 130, as a shell reports a SIGINT
        if command == "run":
            return 0
        print(f"mavsail {command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
