"""The ``kinesym`` command.

Each module in this package adds one subcommand group through ``register(subparsers)``;
they are discovered at start-up, so a stage adds its CLI without touching this file.
A handler returns an exit code. Whatever goes wrong, the user sees one line on stderr:

- any :class:`~kinesym.errors.KinesymError` (and any unusable path, ``OSError``) -> exit 2;
- every output option (``--out``, ``--plot``, ``--save-plan``) is checked before the command
  runs (:func:`kinesym.validate.check_cli_outputs`), so an unwritable place fails at once;
- Ctrl-C at any moment, start-up and imports included -> ``interrupted``, exit 130, and no
  partial output (files are written atomically, output directories as a unit); SIGTERM the
  same way -> ``terminated``, exit 143;
- every command with ``--out`` also takes ``--force``: write into a directory that holds files
  kinesym did not write (kept), or over a file kinesym did not write
  (:mod:`kinesym.ownership`; without it such an output is refused before any work);
- a closed stdout (``kinesym info >&-``) is a one-line error when the command writes to it;
- anything else is a bug: one line naming it, exit 1 (``KINESYM_DEBUG=1`` shows the traceback).

Importing this module is cheap (standard library only); the subcommand modules and their
heavy dependencies are imported inside :func:`main`, under its interrupt handling.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NoReturn

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C so every cleanup runs the same way."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated()

if TYPE_CHECKING:
    import argparse


def _interrupted_at_startup(signum: int, frame: Any) -> None:
    """SIGINT (SIGTERM) before :func:`main` runs: one line, exit 130 (143), nothing else."""
    if signum == signal.SIGTERM:
        os.write(2, b"kinesym: terminated\n")
        os._exit(EXIT_TERMINATED)
    os.write(2, b"kinesym: interrupted\n")
    os._exit(EXIT_INTERRUPTED)


def _is_console_entry() -> bool:
    """True when this process is the ``kinesym`` command (console script or ``python -m kinesym``)."""
    argv0 = sys.argv[0] if sys.argv else ""
    norm = argv0.replace(os.sep, "/")
    return os.path.basename(argv0) == "kinesym" or norm.endswith(("kinesym/__main__.py", "kinesym/cli/__main__.py"))


_STARTUP_HANDLER = False
if _is_console_entry():
    try:
        signal.signal(signal.SIGINT, _interrupted_at_startup)
        signal.signal(signal.SIGTERM, _interrupted_at_startup)
        _STARTUP_HANDLER = True
    except ValueError:  # not the main thread
        pass


def _parser_class() -> type:
    import argparse

    from kinesym.cli._common import NEGATIVE_NUMBER

    class OneLineErrorParser(argparse.ArgumentParser):
        """An ``ArgumentParser`` whose usage errors are one line on stderr and exit code 2.

        A token that starts like a negative number (``-0.19``, ``-0.19,0.0``) is a value, never
        an option (no kinesym option looks like a number; subparsers inherit this class).
        """

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self._negative_number_matcher = NEGATIVE_NUMBER

        def error(self, message: str) -> NoReturn:
            self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")

    return OneLineErrorParser


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every discovered subcommand registered."""
    import importlib
    import pkgutil

    from kinesym import __version__

    parser = _parser_class()(
        prog="kinesym",
        description="Kinesthetic demonstrations to robot skills a planner can sequence.",
    )
    parser.add_argument("--version", action="version", version=f"kinesym {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    _add_force_flags(parser)
    return parser


def _add_force_flags(parser: argparse.ArgumentParser) -> None:
    """Give every (sub)command that has ``--out`` a ``--force`` flag (see the module docstring)."""
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                _add_force_flags(sub)
    if "--out" in parser._option_string_actions and "--force" not in parser._option_string_actions:
        parser.add_argument("--force", action="store_true",
                            help="write even if --out holds files kinesym did not write (they are kept in a "
                                 "directory, replaced if --out is such a file)")


class _ClosedStream:
    """Stands in for a closed stdout: writing to it is a one-line error, not an AttributeError."""

    def write(self, text: str) -> int:
        from kinesym.errors import OutputError

        raise OutputError("cannot write the result: standard output is closed")

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def _say(command: str, message: str) -> None:
    text = " ".join(str(message).split())  # one line, whatever the message holds
    try:
        sys.stderr.write(f"{command}: {text}\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``kinesym`` console script; returns the process exit code."""
    command = "kinesym"
    if _STARTUP_HANDLER and signal.getsignal(signal.SIGINT) is _interrupted_at_startup:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if _STARTUP_HANDLER and signal.getsignal(signal.SIGTERM) is _interrupted_at_startup:
        signal.signal(signal.SIGTERM, _raise_terminated)
    if sys.stdout is None:
        sys.stdout = _ClosedStream()  # type: ignore[assignment]
    try:
        from kinesym.errors import KinesymError

        try:
            parser = build_parser()
            args = parser.parse_args(argv)
            command = f"kinesym {args.command}" if getattr(args, "command", None) else "kinesym"
            handler = getattr(args, "handler", None)
            if handler is None:
                parser.print_help()
                return EXIT_BAD_INPUT if args.command is None and argv else EXIT_OK
            from kinesym.validate import check_cli_outputs

            check_cli_outputs(args)
            return int(handler(args) or EXIT_OK)
        except KinesymError as exc:
            _say(command, f"error: {exc}")
            return EXIT_BAD_INPUT
        except OSError as exc:
            where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
            _say(command, f"error: cannot use{where}: {exc.strerror or type(exc).__name__}")
            return EXIT_BAD_INPUT
        except MemoryError:
            _say(command, "error: out of memory (the input asks for more than this machine has)")
            return EXIT_BAD_INPUT
        except RecursionError:
            _say(command, "error: input nested too deeply")
            return EXIT_BAD_INPUT
        except Exception as exc:  # a bug: still one line for the user
            if os.environ.get("KINESYM_DEBUG"):
                raise
            _say(command, f"internal error: {type(exc).__name__}: {exc} (KINESYM_DEBUG=1 shows the traceback)")
            return EXIT_FAILURE
    except Terminated:
        _say(command, "terminated")
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        _say(command, "interrupted")
        return EXIT_INTERRUPTED
    finally:
        if _STARTUP_HANDLER:  # the command: a Ctrl-C while the interpreter shuts down changes nothing
            # SIG_IGN, process-wide: the interpreter's finalization resets a Python-level handler to SIG_DFL
            # (but leaves SIG_IGN alone), and a thread that does not block SIGINT (BLAS, joblib) would
            # then be killed by a late Ctrl-C after the output was complete.
            try:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
            except ValueError:
                pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
